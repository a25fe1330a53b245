# The tiny preset: every part of FlexMap at a size that trains on 2 CPU cores.
_base_: [flexmap_paper.yaml, ../geometry/vggt_tiny.yaml]
model:
  fusion:
    features: 64
    out_channels: [32, 64, 64, 64]
    conv_at_output_size: true   # output_conv1 at the 16 x 28 output, not at 64 x 112 (CPU speed)
    refine_at_output_size: true # refinenet1's second unit at the output size too (CPU speed, docs/model.md)
    fuse_at_output_size: true   # the finest level and all of refinenet1 at the output size (CPU speed)
  enhancer:
    num_layers: 2
    num_heads: 4
    ffn_dims: 128
  decoder:
    num_layers: 3
    num_instances: 20
    self_attention: decoupled   # MapTRv2's decoupled self-attention (CPU speed)
    num_heads: 4
    ffn_dims: 128
    dropout: 0.0
