# Deployment (docs/deployment.md): TorchScript export, its metadata, the runner of exported or eager
# models.
flexmap_area(deploy TORCH
  SOURCES
    traced_module.cpp
    export_model.cpp
    inference_model.cpp
  DEPS
    flexmap_core flexmap_io flexmap_model flexmap_inference flexmap_training nlohmann_json::nlohmann_json
)
target_compile_definitions(flexmap_deploy PRIVATE FLEXMAP_VERSION="${PROJECT_VERSION}")
