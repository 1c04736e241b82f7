#!/usr/bin/env bash
# Configures and builds clic into $CLIC_BUILD_DIR (default _build/): everything (core, ROS shell,
# tools, tests, benchmarks), or only the named targets and what they need (--target all: everything
# but the benchmarks).
#   scripts/build.sh [--target NAME ...] [extra cmake args...]      e.g. --target clic_offline, -DCMAKE_BUILD_TYPE=Debug
# Environment: CLIC_BUILD_DIR, CLIC_BUILD_TYPE (default Release), CLIC_JOBS (default: all cores).
set -euo pipefail
targets=() cmake_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --target) targets+=(--target "$2"); shift 2 ;;
    *) cmake_args+=("$1"); shift ;;
  esac
done
set --
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
jobs="${CLIC_JOBS:-$(nproc)}"
# Ninja when available on a first configure: it builds the independent objects of all targets in
# parallel (the Makefiles' top level is serial).
mkdir -p "$CLIC_BUILD_DIR"
generator=()
[ ! -f "$CLIC_BUILD_DIR/CMakeCache.txt" ] && command -v ninja > /dev/null && generator=(-G Ninja)
cmake -S "$CLIC_ROOT" -B "$CLIC_BUILD_DIR" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE="${CLIC_BUILD_TYPE:-Release}" \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  ${cmake_args[@]+"${cmake_args[@]}"} > "$CLIC_BUILD_DIR/configure.log" 2>&1 \
  || { cat "$CLIC_BUILD_DIR/configure.log" >&2; echo "build.sh: cmake configure failed" >&2; exit 1; }
# No --target: `all` and the benchmarks (not in `all`; absent with -DCLIC_BUILD_BENCHMARKS=OFF).
if [ ${#targets[@]} = 0 ]; then
  targets=(--target all)
  grep -q '^CLIC_BUILD_BENCHMARKS:BOOL=ON' "$CLIC_BUILD_DIR/CMakeCache.txt" && targets+=(--target clic_benchmarks)
fi
cmake --build "$CLIC_BUILD_DIR" --parallel "$jobs" "${targets[@]}"
names=()
for ((i = 1; i < ${#targets[@]}; i += 2)); do names+=("${targets[i]}"); done
echo "build.sh: built ${names[*]} in $CLIC_BUILD_DIR; 'source scripts/env.sh' to use rosrun/roslaunch"
