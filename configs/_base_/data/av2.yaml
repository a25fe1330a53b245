# Argoverse 2 sensor dataset (the reader is upcoming: docs/design.md section 7).
_base_: ../cameras/av2.yaml
data:
  dataset: av2
  image_size: [294, 518]
