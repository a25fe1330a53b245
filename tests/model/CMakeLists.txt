flexmap_test(model TORCH
  test_rope.cpp
  test_layers.cpp
  test_attention.cpp
  test_block.cpp
  test_patch_embed.cpp
  test_activation_checkpoint.cpp
  test_aggregator.cpp
  test_small_matmul.cpp
  test_window_partition.cpp
  test_enhancer.cpp
  test_deformable_attention.cpp
  test_decoder_layer.cpp
  test_prediction_heads.cpp
  test_decoder.cpp
  test_pyramid_fusion.cpp
  test_flexmap.cpp
)
