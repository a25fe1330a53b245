# The built-in synthetic driving world (generated on the fly, no files needed).
_base_: ../cameras/nuscenes.yaml
data:
  dataset: synthetic
  image_size: [112, 196]
  gt:
    bev_range: [-30.0, -30.0, 30.0, 30.0]
    patch_size: 120.0
    num_points: 20
    eval_num_points: 100
    min_piece_length: 1.0
