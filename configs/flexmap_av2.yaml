# The paper model on Argoverse 2 (docs/datasets.md): frozen VGGT-1B (official weights), trained on
# front, rear and full (the 7 ring cameras), evaluated on the paper's front / rear / full. Set the
# data root and the VGGT checkpoint, prepare once, then train and evaluate:
#   flexmap_prepare --config configs/flexmap_av2.yaml --set data.av2.root=/data/av2/sensor \
#       --set model.geometry.checkpoint=/weights/vggt_1b.pt
#   flexmap_train   --config configs/flexmap_av2.yaml --set ... (the same two settings)
_base_: [_base_/model/flexmap_paper.yaml, _base_/data/av2.yaml, _base_/train/paper.yaml]
run:
  name: flexmap_av2
  device: cuda
# On the GPU as the paper trains: bf16 autocast (the frozen VGGT; train.bf16_trainable extends it)
# and gradient checkpointing of the trained modules.
train:
  camera_configs: [front, rear, full]
  bf16: true
  activation_checkpointing: true
eval:
  bf16: true
  # The fixed temporal input: full has 7 cameras, so S = 7 x T <= 24 trains T <= 3 only; evaluation
  # uses T = 3, the longest context every AV2 configuration trained with (nuScenes: 4).
  num_frames: 3
