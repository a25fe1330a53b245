# nuScenes (v1.0 tables + map expansion v1.3). Set data.root to the dataset folder.
_base_: ../cameras/nuscenes.yaml
data:
  dataset: nuscenes
  root: data/nuscenes
  version: v1.0-trainval
  image_size: [294, 518]
