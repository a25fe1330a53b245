# nuScenes (v1.0 tables + map expansion v1.3; docs/datasets.md). Set data.nuscenes.root to the
# dataset folder (it holds v1.0-trainval/, maps/expansion/, samples/).
_base_: ../cameras/nuscenes.yaml
data:
  dataset: nuscenes
  image_size: [294, 518]
  nuscenes:
    root: data/nuscenes
    version: v1.0-trainval
    split_file: configs/splits/nuscenes.json
    train_split: train
    val_split: val
    cache_dir: ""            # "" = <root>/flexmap_cache (GT caches, the val split's ground_truth.json)
