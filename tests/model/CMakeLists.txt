flexmap_test(model TORCH
  test_rope.cpp
  test_layers.cpp
  test_attention.cpp
  test_block.cpp
  test_patch_embed.cpp
  test_activation_checkpoint.cpp
  test_aggregator.cpp
)
