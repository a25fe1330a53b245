flexmap_area(model TORCH
  SOURCES
    layers/layers.cpp
    layers/attention.cpp
    layers/activation_checkpoint.cpp
    layers/small_matmul.cpp
    layers/rope.cpp
    vggt/block.cpp
    vggt/patch_embed.cpp
    vggt/aggregator.cpp
    fusion/dpt_pos_embed.cpp
    fusion/dpt_blocks.cpp
    fusion/pyramid_fusion.cpp
    enhancer/window_partition.cpp
    enhancer/enhancer.cpp
    decoder/deformable_attention.cpp
    decoder/decoder_layer.cpp
    decoder/prediction_heads.cpp
    decoder/decoder.cpp
    flexmap.cpp
  DEPS
    flexmap_io flexmap_core Eigen3::Eigen
)

