# The training benchmark's config (scripts/gpu_check/benchmarks.tsv, docs/gpu_check.md): the paper
# model on the synthetic world at 294 x 518, CUDA with bf16 autocast and activation checkpointing,
# random geometry weights (timing only: no checkpoint is read). No shipped config combines the paper
# model with the synthetic data. The _base_ paths are relative to this file.
_base_: [../../configs/_base_/model/flexmap_paper.yaml, ../../configs/_base_/data/synthetic.yaml,
         ../../configs/_base_/train/paper.yaml]
run: {name: gpu_check_train, device: cuda}
data: {image_size: [294, 518]}
train: {bf16: true, activation_checkpointing: true}
model: {geometry: {random_weights: true}}
