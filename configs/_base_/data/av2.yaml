# Argoverse 2 sensor dataset. Set data.root to the folder holding train/ val/ test/.
_base_: ../cameras/av2.yaml
data:
  dataset: av2
  root: data/av2
  image_size: [294, 518]
