#!/usr/bin/env bash
# THE main-job command: installs what is missing, builds the two programs it needs, and runs the
# estimator on the default simulated data: a 30 s NTU VIRAL-layout drone flight in a hall
# (simulated once into $CLIC_DEMO_OUT/data), CLIO through clic_offline, scored with evo against the
# ground truth. One console line per stage; each stage's full output goes to $CLIC_DEMO_OUT/logs/.
#   bash scripts/demo.sh [--set key=value ...]       (overrides go to clic_offline)
# Works as root or as a user with sudo (only the package install needs root).
# Environment: CLIC_SKIP_SETUP=1 skips the install step; CLIC_DEMO_OUT (default _build/demo).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
args=("$@")
set --
root="$(cd "$here/.." && pwd)"
out="${CLIC_DEMO_OUT:-${CLIC_BUILD_DIR:-$root/_build}/demo}"
logs="$out/logs"
mkdir -p "$logs"
# stage NAME LOG CMD...: one line, the command's output in LOG (its end shown if it fails).
stage() {
  local name=$1 log=$2 t0=$SECONDS
  shift 2
  printf 'demo.sh: %s ... ' "$name"
  if "$@" > "$log" 2>&1; then
    echo "done in $((SECONDS - t0)) s"
  else
    echo "FAILED (exit $?); the end of $log:"
    tail -n 30 "$log"
    exit 1
  fi
}
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || stage "installing what is missing (Debian packages, evo)" "$logs/setup.log" bash "$here/setup.sh"
stage "building clic_offline and clic_simulate" "$logs/build.log" \
  bash "$here/build.sh" --target clic_offline --target clic_simulate
source "$here/env.sh"
seq="$out/data/viral_hall_drone_30s"
if [ ! -f "$seq/sequence.bag" ]; then
  stage "simulating the default sequence (30 s, NTU VIRAL layout, hall, drone)" "$logs/simulate.log" \
    bash "$here/simulate" --layout viral --scene hall --motion drone --duration 30 --seed 1 --no-camera --out "$seq"
fi
echo "demo.sh: running CLIO (config/viral/clio.yaml) on $seq/sequence.bag"
"$CLIC_BUILD_DIR/devel/lib/clic/clic_offline" --config "$CLIC_ROOT/config/viral/clio.yaml" --bag "$seq/sequence.bag" \
  --out "$out/clio" ${args[@]+"${args[@]}"}
stage "scoring with evo against the ground truth" "$logs/evaluate.log" \
  bash "$here/evaluate" "$out/clio/trajectory.tum" "$seq/ground_truth.tum" --out "$out/clio"
echo "demo.sh: APE $(grep -E "translation rmse" "$logs/evaluate.log" | sed 's/^ *//'), real-time factor" \
  "$("$CLIC_PYTHON" -c 'import json, sys; print("%.3f" % json.load(open(sys.argv[1]))["real_time_factor"])' "$out/clio/timing.json")"
echo "demo.sh: results in $out/clio (trajectory.tum, timing.json, config_used.yaml, map.pcd, ape.json, ape.png)"
