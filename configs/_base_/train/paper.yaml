# The paper's schedule: AdamW lr 2e-4 (stated for 48 frames per device), wd 0.01, linear warm-up,
# cosine to 1e-5; 48 frames per device with dynamic batching over camera configurations.
train:
  max_iters: 60000
  frames_per_batch: 48
  camera_configs: [front, back, front_back, all6, front3, back3, sides, four]
  num_frames: [1, 2, 3, 4]
  log_interval: 50
  checkpoint_interval: 2000
  eval_interval: 10000
  num_workers: 8
  optimizer:
    lr: 2.0e-4
    weight_decay: 0.01
    grad_clip: 35.0
    warmup_iters: 500
    min_lr: 1.0e-5
    reference_batch: 48
