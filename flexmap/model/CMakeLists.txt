flexmap_area(model TORCH
  SOURCES
    vggt/rope.cpp
    vggt/layers.cpp
    vggt/parallel.cpp
    vggt/blas_threads.cpp
    vggt/attention.cpp
    vggt/block.cpp
    vggt/patch_embed.cpp
    vggt/activation_checkpoint.cpp
    vggt/aggregator.cpp
    small_matmul.cpp
    window_partition.cpp
    enhancer.cpp
    deformable_attention.cpp
    decoder_layer.cpp
    prediction_heads.cpp
    decoder.cpp
    dpt_pos_embed.cpp
    dpt_blocks.cpp
    pyramid_fusion.cpp
    flexmap.cpp
  DEPS
    flexmap_core Eigen3::Eigen
)

# parallel.cpp alone is built with OpenMP (see vggt/parallel.h); it includes no torch header.
find_package(OpenMP REQUIRED COMPONENTS CXX)
set_source_files_properties(vggt/parallel.cpp PROPERTIES
  COMPILE_OPTIONS "${OpenMP_CXX_FLAGS}"
  SKIP_PRECOMPILE_HEADERS ON)
target_link_libraries(flexmap_model PRIVATE ${OpenMP_CXX_LIBRARIES})  # the runtime only: no -fopenmp elsewhere
