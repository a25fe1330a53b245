# The main job's world read from disk through the nuScenes reader (docs/datasets.md, "End to end"):
# first write the copy with
#   build/apps/flexmap_synth --config configs/smoke.yaml --nuscenes work_dirs/smoke_nuscenes_data
# then train / evaluate with this config exactly as with configs/smoke.yaml.
_base_: smoke.yaml
run:
  name: smoke_nuscenes
data:
  dataset: nuscenes
  nuscenes:
    root: work_dirs/smoke_nuscenes_data
    version: v1.0-synthetic
    split_file: work_dirs/smoke_nuscenes_data/splits.json
    train_split: train
    val_split: val
