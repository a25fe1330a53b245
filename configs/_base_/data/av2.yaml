# Argoverse 2 sensor dataset (Feather tables + log map archives; docs/datasets.md). Set
# data.av2.root to the dataset folder (it holds train/, val/, test/ with one folder per log).
_base_: ../cameras/av2.yaml
data:
  dataset: av2
  image_size: [294, 518]
  av2:
    root: data/av2/sensor
    split_file: configs/splits/av2.json
    excluded_logs_file: configs/splits/av2_excluded_logs.json   # MapTRv2's six failed logs
    train_split: train
    val_split: val
    train_interval: 1          # every lidar sweep (10 Hz), as MapTRv2 trains
    val_interval: 4            # every 4th sweep (2.5 Hz), as MapTRv2 evaluates
    camera_tolerance_ms: 25    # half a 20 Hz camera frame
    pose_tolerance_ms: 10
    image_policy: crop         # 2048 x 1550 -> 518 x 392 -> centre 518 x 294; the portrait front camera keeps its width
    crop_anchor_y: 0.5
    cache_dir: ""              # "" = <root>/flexmap_cache (GT caches, the val split's ground_truth.json)
