#!/usr/bin/env bash
# THE main-job command: installs what is missing, builds, and runs the estimator on the default
# simulated data: a 30 s NTU VIRAL-layout drone flight in a hall (simulated once into
# $CLIC_DEMO_OUT/data), CLIO through clic_offline, scored with evo against the ground truth.
#   scripts/demo.sh [--set key=value ...]       (overrides go to clic_offline)
# Environment: CLIC_SKIP_SETUP=1 skips the install step; CLIC_DEMO_OUT (default _build/demo).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
args=("$@")
set --
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
bash "$here/build.sh"
source "$here/env.sh"
out="${CLIC_DEMO_OUT:-$CLIC_BUILD_DIR/demo}"
seq="$out/data/viral_hall_drone_30s"
if [ ! -f "$seq/sequence.bag" ]; then
  echo "demo.sh: simulating the default sequence into $seq"
  bash "$here/simulate" --layout viral --scene hall --motion drone --duration 30 --seed 1 --no-camera --out "$seq"
fi
rosrun clic clic_offline --config "$CLIC_ROOT/config/viral/clio.yaml" --bag "$seq/sequence.bag" \
  --out "$out/clio" "${args[@]}"
bash "$here/evaluate" "$out/clio/trajectory.tum" "$seq/ground_truth.tum" --out "$out/clio"
echo "demo.sh: results in $out/clio (trajectory.tum, timing.json, config_used.yaml, ape.json, ape.png)"
