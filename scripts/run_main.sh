#!/usr/bin/env bash
# The main job (README): installs dependencies, builds, then trains the tiny FlexMap preset on the
# built-in synthetic world on the CPU (configs/smoke.yaml; 28 min of training + 1.6 min of evaluation on 2 idle cores),
# evaluates it on 200 held-out samples for front, back, front_back and all6, plots the loss curve
# and prints where the report, metrics and pictures are. Extra arguments go to flexmap_train
# (e.g. --resume after an interruption, --set train.max_iters=100 for a short run).
#   FLEXMAP_WORK_DIR   run folder (default: work_dirs/smoke)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
bin=${FLEXMAP_BUILD_DIR:-build}/apps
work_dir=${FLEXMAP_WORK_DIR:-work_dirs/smoke}
# OpenMP threads that spin while waiting lose whole time slices when anything else runs on the
# machine (20x slower steps measured on 2 busy cores); passive waiting costs nothing when idle.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
# OpenBLAS (Debian's libtorch) runs the linear layers' products on its own thread pool, whose idle
# threads spin in sched_yield for 2^28 cycles by default: with 2 BLAS threads that sleep after
# 2^4 cycles (OPENBLAS_THREAD_TIMEOUT=4) smoke steps are 12-17 % shorter than with 1 BLAS thread
# (docs/training.md); with the default spin they are up to 16 % longer.
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-2}
export OPENBLAS_THREAD_TIMEOUT=${OPENBLAS_THREAD_TIMEOUT:-4}

"$bin/flexmap_env"
"$bin/flexmap_train" --config configs/smoke.yaml --work-dir "$work_dir" "$@"
"$bin/flexmap_export" --config configs/smoke.yaml --work-dir "$work_dir/export" ||
  echo "main job: export skipped (TorchScript export has not landed yet)"

echo
echo "main job finished: $work_dir"
echo "  report and metrics: $work_dir/eval/iter_*/metrics.md, metrics.json"
echo "  pictures:           $work_dir/eval/iter_*/vis/"
echo "  loss curve:         $work_dir/loss_curve.png"
echo "  checkpoints:        $work_dir/checkpoints/ (latest: $(cat "$work_dir/checkpoints/latest" 2>/dev/null || echo none))"
