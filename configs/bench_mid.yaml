# A mid-size FlexMap for CPU measurements of training memory (bench_train; docs/training.md,
# "GPU settings: gradient checkpointing and bf16"): the paper's trained modules (fusion C = 256
# with its channel widths, 4 enhancer layers, 6 decoder layers of 50 x 20 queries, 8 heads, the
# paper's FFN widths and full self-attention) on the tiny frozen geometry transformer, at the smoke
# run's image size. Its figures: docs/results.md.
_base_: smoke.yaml
run:
  name: bench_mid
model:
  fusion:
    features: 256
    out_channels: [256, 512, 1024, 1024]
    at_output_size: none
  enhancer:
    num_layers: 4
    num_heads: 8
    ffn_dims: 1024
  decoder:
    num_layers: 6
    num_instances: 50
    num_heads: 8
    ffn_dims: 512
    self_attention: full
    dropout: 0.1
