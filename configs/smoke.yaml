# The main job: the tiny preset trained on the on-the-fly synthetic world on 2 CPU cores over
# mixed camera configurations (every configuration of docs/design.md section 3, T in {1, 2}), then
# evaluated per view on 200 held-out validation samples (other seeds; one in 10 frames of 50 val
# scenes) for front, back, front_back and all6 (README, first command; docs/training.md). Its
# figures: docs/results.md.
_base_: [_base_/model/flexmap_tiny.yaml, _base_/data/synthetic.yaml, _base_/train/paper.yaml]
model:
  geometry:
    # Frozen as the paper's VGGT: a shorter step, the same loss per step
    # (docs/experiments/smoke_recipe.md).
    frozen: true
  aux_seg:
    pv_seg: true            # MapTRv2's auxiliary perspective-view segmentation head (training only)
run:
  name: smoke
  seed: 0
  num_threads: 2
data:
  # The lower part of a 165 x 294 image: the top crop drops the sky rows (the level horizon is at
  # row 8), so the ground gets 1.5x the resolution of a 112 x 196 image for about the same tokens.
  image_size: [84, 294]
  synthetic:
    # 50 val scenes of 40 frames, of which eval.sample_stride scores one in 10: 200 samples 5 s
    # of driving apart. 200 consecutive frames would be 5 scenes only: on other val worlds a
    # model's mAP on them moved far more than on these 50 scenes
    # (docs/experiments/seed_and_valset.md).
    num_val_samples: 2000
    principal_row: 0.1
train:
  max_iters: 3200
  frames_per_batch: 6
  camera_configs: [front, back, front_back, all6, front3, back3, sides, four]
  # all6 in a third of the steps: drawn uniformly, the side cameras got far fewer frames per step
  # than CAM_FRONT and scored lowest; with all6 in half of the steps (weight 12), front lost
  # precision and all6 gained nothing measurable (docs/experiments/smoke_recipe.md)
  camera_config_weights: {all6: 6}
  num_frames: [1, 2]
  min_frames: 1             # single-frame steps too (front and back with T = 1): the recorded recipe
  log_interval: 20
  checkpoint_interval: 200
  eval_interval: 0
  num_workers: 1
  loss:
    # MapTRv2: 2.0; 20 lets the features learn the lines (docs/experiments/smoke_recipe.md)
    pv_seg_weight: 20.0
  optimizer:
    # A lower lr learned slower, a higher one gave no better mAP (docs/experiments/smoke_recipe.md)
    lr: 5.0e-4
    warmup_iters: 60
    min_lr: 1.0e-5
    reference_batch: 0      # no batch scaling: the lr is stated for these 6 frames
eval:
  num_frames: 1             # the recorded protocol of the smoke run: single-frame evaluation (docs/training.md)
  top_k: 30
  sample_stride: 10
  vis: 4
  # The short CPU run's scores stay low: draw and rasterise from 0.2 so that pictures and mIoU
  # show its best predictions (AP uses every prediction regardless).
  score_threshold: 0.2
  camera_configs: [front, back, front_back, all6]
export:
  camera_config: all6
