# configs/smoke_av2.yaml's world read from disk through the Argoverse 2 reader (docs/datasets.md,
# "End to end"): write the copy first (see configs/smoke_av2.yaml), then train / evaluate with this
# config exactly as with configs/smoke_av2.yaml.
_base_: smoke_av2.yaml
run:
  name: smoke_av2_data
data:
  dataset: av2
  av2:
    root: work_dirs/smoke_av2_data
    split_file: work_dirs/smoke_av2_data/splits.json
    excluded_logs_file: ""
    # every frame, as the on-the-fly world (eval.sample_stride picks the scored ones)
    val_interval: 1
    image_policy: stretch
