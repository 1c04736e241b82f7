#!/usr/bin/env bash
# Configures and builds clic (core, ROS shell, tests, benchmarks) into $CLIC_BUILD_DIR (default _build/).
#   scripts/build.sh [extra cmake args...]      e.g. -DCMAKE_BUILD_TYPE=Debug
# Environment: CLIC_BUILD_DIR, CLIC_BUILD_TYPE (default Release), CLIC_JOBS (default: all cores).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
jobs="${CLIC_JOBS:-$(nproc)}"
cmake -S "$CLIC_ROOT" -B "$CLIC_BUILD_DIR" \
  -DCMAKE_BUILD_TYPE="${CLIC_BUILD_TYPE:-Release}" \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  "$@"
cmake --build "$CLIC_BUILD_DIR" -- -j"$jobs"
echo "build.sh: built in $CLIC_BUILD_DIR; 'source scripts/env.sh' to use rosrun/roslaunch"
