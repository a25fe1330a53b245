# FlexMap as in the paper: frozen VGGT-1B, DPT fusion of layers {4,11,17,23} to C = 256 at
# stride 7, 4-layer spatial-temporal enhancer (window 5), 6-layer camera-aware decoder with
# N = 50 instances x P = 20 points, 8 heads, K = 4 sampling points.
_base_: ../geometry/vggt_1b.yaml
model:
  fusion:
    features: 256
    out_channels: [256, 512, 1024, 1024]
    down_ratio: 7
  enhancer:
    enabled: true
    num_layers: 4
    num_heads: 8
    window: 5
    ffn_dims: 1024
  decoder:
    camera_aware: true
    num_layers: 6
    num_instances: 50
    num_points: 20
    num_heads: 8
    num_sampling_points: 4
    ffn_dims: 512
