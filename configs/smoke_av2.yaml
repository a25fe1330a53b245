# The main job's recipe on the synthetic world with the Argoverse 2 ring (rig av2_7, the AV2 camera
# configurations front / rear / full). Write it in AV2 layout with
#   build/apps/flexmap_synth --config configs/smoke_av2.yaml --av2 work_dirs/smoke_av2_data
# and read it back through the AV2 reader with configs/smoke_av2_data.yaml (docs/datasets.md).
_base_: [smoke.yaml, _base_/cameras/av2.yaml]
run:
  name: smoke_av2
data:
  synthetic:
    rig: av2_7
train:
  camera_config_weights: {_delete_: true}   # smoke.yaml weights all6, which AV2 does not have
