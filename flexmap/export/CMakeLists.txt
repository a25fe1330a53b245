# TorchScript export (docs/deployment.md). The area is named `torchscript` because the target name
# flexmap_export belongs to the app (apps/flexmap_export.cpp).
flexmap_area(torchscript TORCH
  SOURCES
    traced_module.cpp
    export_model.cpp
    inference_model.cpp
  DEPS
    flexmap_core flexmap_model flexmap_inference flexmap_training nlohmann_json::nlohmann_json
)
target_compile_definitions(flexmap_torchscript PRIVATE FLEXMAP_VERSION="${PROJECT_VERSION}")
