#!/usr/bin/env bash
# THE main-job command: installs what is missing, builds, and runs the main job on the default data.
# Until the estimator lands, the main job is the spline demo: fit the continuous-time trajectory to
# a built-in motion, print its queries, write it as TUM to $CLIC_DEMO_OUT (default _build/demo/).
# Environment: CLIC_SKIP_SETUP=1 skips the install step.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
bash "$here/build.sh"
source "$here/env.sh"
out="${CLIC_DEMO_OUT:-$CLIC_BUILD_DIR/demo}"
mkdir -p "$out"
rosrun clic clic_spline_demo --out "$out/spline_demo.tum" "$@"
