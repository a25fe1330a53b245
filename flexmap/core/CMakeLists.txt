flexmap_area(core TORCH
  SOURCES
    error.cpp
    config_tree.cpp
    config_reader.cpp
    logging.cpp
    progress.cpp
    atomic_file.cpp
    stop_signal.cpp
    work_dir_lock.cpp
    command_line.cpp
    text.cpp
    memory_usage.cpp
    threading/parallel_chunks.cpp
    threading/blas.cpp
    threading/runtime_env.cpp
  DEPS
    spdlog::spdlog ${FLEXMAP_YAML_TARGET} nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS}
)

# threading/parallel_chunks.cpp alone is built with OpenMP (see threading/parallel_chunks.h); it
# includes no torch header.
find_package(OpenMP REQUIRED COMPONENTS CXX)
set_source_files_properties(threading/parallel_chunks.cpp PROPERTIES
  COMPILE_OPTIONS "${OpenMP_CXX_FLAGS}"
  SKIP_PRECOMPILE_HEADERS ON)
target_link_libraries(flexmap_core PRIVATE ${OpenMP_CXX_LIBRARIES})  # the runtime only: no -fopenmp elsewhere
