#!/usr/bin/env bash
# The main job (README): installs dependencies, builds, then trains the tiny FlexMap preset on the
# built-in synthetic world on the CPU (configs/smoke.yaml; 28 min of training + 1.6 min of evaluation on 2 idle cores),
# evaluates it on 200 held-out samples for front, back, front_back and all6, plots the loss curve,
# exports it as TorchScript, runs the export on 3 val samples (flexmap_infer) and prints where the
# report, metrics, pictures, exported model and its drawings are. Extra arguments go to flexmap_train
# (e.g. --resume after an interruption, --set train.max_iters=100 for a short run).
#   FLEXMAP_WORK_DIR   run folder (default: work_dirs/smoke)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
bin=${FLEXMAP_BUILD_DIR:-build}/apps
work_dir=${FLEXMAP_WORK_DIR:-work_dirs/smoke}
# The apps set the OpenMP / OpenBLAS start-up variables they need themselves (passive OpenMP
# waiting, one OpenBLAS thread per core that sleeps when idle: flexmap/core/threading/runtime_env.h).

"$bin/flexmap_env"
"$bin/flexmap_train" --config configs/smoke.yaml --work-dir "$work_dir" "$@"
checkpoint="$work_dir/checkpoints/$(cat "$work_dir/checkpoints/latest")"
# The trained model as one TorchScript file (6 views, T = 1), then run on 3 synthetic val samples.
"$bin/flexmap_export" --config configs/smoke.yaml --checkpoint "$checkpoint" --work-dir "$work_dir/export"
"$bin/flexmap_infer" --config configs/smoke.yaml --model "$work_dir/export/model.torchscript.pt" --samples 3 \
  --work-dir "$work_dir/infer"

echo
echo "main job finished: $work_dir"
echo "  report and metrics: $work_dir/eval/iter_*/metrics.md, metrics.json"
echo "  pictures:           $work_dir/eval/iter_*/vis/"
echo "  loss curve:         $work_dir/loss_curve.png"
echo "  checkpoints:        $work_dir/checkpoints/ (latest: $(cat "$work_dir/checkpoints/latest" 2>/dev/null || echo none))"
echo "  exported model:     $work_dir/export/model.torchscript.pt (docs/deployment.md)"
echo "  its predictions:    $work_dir/infer/predictions.json, drawings $work_dir/infer/*.png"
