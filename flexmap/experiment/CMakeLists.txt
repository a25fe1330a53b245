# The top library (docs/design.md section 5): the root experiment options, loading an experiment,
# the shared main() of the apps and the environment report (library versions).
flexmap_area(experiment TORCH
  SOURCES
    experiment_config.cpp
    app.cpp
    distributed_setup.cpp
    env_info.cpp
    export_settings.cpp
    benchmark_presets.cpp
  DEPS
    flexmap_core flexmap_distributed flexmap_data_registry flexmap_deploy opencv_core GEOS::geos_c spdlog::spdlog
)
# A CUDA build of libtorch (TorchConfig found libc10_cuda): the CUDA allocator's statistics.
if(C10_CUDA_LIBRARY)
  target_compile_definitions(flexmap_experiment PRIVATE FLEXMAP_WITH_CUDA=1)
endif()
