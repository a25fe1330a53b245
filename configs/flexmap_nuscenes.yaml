# The paper model on nuScenes: frozen VGGT-1B (official weights), mixed camera configurations.
_base_: [_base_/model/flexmap_paper.yaml, _base_/data/nuscenes.yaml, _base_/train/paper.yaml]
run:
  name: flexmap_nuscenes
  device: cuda
