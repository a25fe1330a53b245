# The main job: the tiny preset trained on the on-the-fly synthetic world on 2 CPU cores over
# mixed camera configurations, then evaluated and exported (README, first command).
_base_: [_base_/model/flexmap_tiny.yaml, _base_/data/synthetic.yaml, _base_/train/paper.yaml]
run:
  name: smoke
  seed: 0
  num_threads: 2
train:
  max_iters: 2000
  frames_per_batch: 12
  num_frames: [1, 2]
  log_interval: 10
  checkpoint_interval: 250
  eval_interval: 0
  num_workers: 1
  optimizer:
    warmup_iters: 100
    reference_batch: 0
eval:
  top_k: 30
  vis: 4
export:
  camera_config: all6
