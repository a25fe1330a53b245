# The paper model on nuScenes (docs/datasets.md): frozen VGGT-1B (official weights), trained on the
# eight camera configurations, evaluated on front, back, front_back and all6. Set the data root and
# the VGGT checkpoint, prepare once, then train and evaluate:
#   flexmap_prepare --config configs/flexmap_nuscenes.yaml --set data.nuscenes.root=/data/nuscenes \
#       --set model.geometry.checkpoint=/weights/vggt_1b.pt
#   flexmap_train   --config configs/flexmap_nuscenes.yaml --set ... (the same two settings)
_base_: [_base_/model/flexmap_paper.yaml, _base_/data/nuscenes.yaml, _base_/train/paper.yaml]
run:
  name: flexmap_nuscenes
  device: cuda
# On the GPU as the paper trains: bf16 autocast (the frozen VGGT; train.bf16_trainable extends it)
# and gradient checkpointing of the trained modules.
train:
  camera_configs: [front, back, front_back, all6, front3, back3, sides, four]
  bf16: true
  activation_checkpointing: true
eval:
  camera_configs: [front, back, front_back, all6]
  bf16: true
