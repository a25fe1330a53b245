flexmap_area(core TORCH
  SOURCES
    error.cpp
    config_tree.cpp
    config_reader.cpp
    experiment_config.cpp
    logging.cpp
    progress.cpp
    atomic_file.cpp
    command_line.cpp
    app.cpp
    env_info.cpp
    state_dict.cpp
    torch_zip.cpp
    pickle_reader.cpp
    safetensors.cpp
  DEPS
    spdlog::spdlog ${FLEXMAP_YAML_TARGET} opencv_core GEOS::geos_c nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS}
)
