# The paper model on Argoverse 2.
_base_: [_base_/model/flexmap_paper.yaml, _base_/data/av2.yaml, _base_/train/paper.yaml]
run:
  name: flexmap_av2
  device: cuda
train:
  camera_configs: [front, rear, full]
