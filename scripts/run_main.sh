#!/usr/bin/env bash
# The main job (README): installs dependencies, builds, then runs the smoke experiment on the
# built-in synthetic world on the CPU. Until training, evaluation and export land, it reports the
# environment and validates the smoke config (writing the resolved config to the work dir).
#   FLEXMAP_WORK_DIR   run folder (default: work_dirs/smoke)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
bin=${FLEXMAP_BUILD_DIR:-build}/apps
work_dir=${FLEXMAP_WORK_DIR:-work_dirs/smoke}

"$bin/flexmap_env" --bench
"$bin/flexmap_train" --config configs/smoke.yaml --work-dir "$work_dir" --check-config "$@"

echo
echo "main job: environment checked; configs/smoke.yaml is valid."
echo "  resolved config: $work_dir/config.yaml"
echo "  log:             $work_dir/log.txt"
echo "  (training, evaluation and export join this job as their issues land)"
