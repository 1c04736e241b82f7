#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run (scripts/test.sh --sanitize; CI after the tests): builds the
# targets listed below with -DCLIC_SANITIZE=ON (RelWithDebInfo = -O1 -g1) into ${CLIC_BUILD_DIR}_asan,
# simulates an 8 s NTU VIRAL-layout drone flight in the hall (one Ouster, no camera; the LiDAR silent
# for 1 s, an IMU gap of 0.3 s), runs
# clic_offline on it, runs each listed gtest binary, and prints one summary line with the timings.
# Exits non-zero on any failure or sanitizer report (leaks included).
#   scripts/sanitize.sh [extra cmake args...]
# Environment: CLIC_BUILD_DIR (the sanitized tree is ${CLIC_BUILD_DIR}_asan), CLIC_JOBS (default:
# all cores). No suppressions are needed (none of ROS, rosbag, Ceres, OpenCV, TBB or OpenMP reports).
set -euo pipefail
# Every name must be a target of the project (a missing one fails the run); those built into
# test_bin/ are run as test binaries.
targets="clic_simulate clic_offline test_bad_imu test_pointcloud_conversion test_image_conversion test_robustness
         fuzz_pointcloud2_replay fuzz_imu_replay"
# Arguments of a test binary (default: none, every gtest case): the robustness cases whose paths the
# bag run below does not take (a time jump and its new segment, a seeded re-initialization, refused
# images); the fuzz targets' replay on their seed corpus and its mutations.
declare -A test_args=(
  [test_robustness]="--gtest_filter=*Images*:*TimeGoingBack*:*LostMapAlignment*:*BeyondPhysicalBounds*"
  [fuzz_pointcloud2_replay]="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/test/ros/fuzz/corpus/pointcloud2"
  [fuzz_imu_replay]="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/test/ros/fuzz/corpus/imu"
)

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/env.sh"
asan="${CLIC_BUILD_DIR}_asan"
jobs="${CLIC_JOBS:-$(nproc)}"
work="$asan/sanitize_run"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# A sourced devel space of the normal build would put its uninstrumented libclic_*.so first.
export LD_LIBRARY_PATH="$asan/devel/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

summary=() failed=()
# step NAME LOG CMD...: runs CMD with its output in LOG, times it, and fails it on a non-zero exit or
# a sanitizer report in LOG.
step() {
  local name=$1 log=$2 t0 rc=0
  shift 2
  t0=$(date +%s.%N)
  "$@" > "$log" 2>&1 || rc=$?
  local dt
  dt=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }')
  if [ "$rc" = 0 ] && grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:" "$log"; then rc=sanitizer; fi
  if [ "$rc" = 0 ]; then
    summary+=("$name ${dt}s")
  else
    summary+=("$name ${dt}s FAILED")
    failed+=("$name")
    echo "sanitize.sh: $name failed (exit $rc); the end of $log:" >&2
    tail -n 80 "$log" >&2
  fi
  [ "$rc" = 0 ]
}
finish() {
  local line
  line=$(printf '%s, ' "${summary[@]}")
  if [ ${#failed[@]} = 0 ]; then
    echo "sanitize.sh: OK: ${line%, }"
  else
    echo "sanitize.sh: FAILED (${failed[*]}): ${line%, }"
    exit 1
  fi
}

# Ninja when available: the Makefiles build the listed targets one after another on one core (the
# top-level Makefile is .NOTPARALLEL) and compile no target's objects before its libraries are linked.
generator=()
[ ! -f "$asan/CMakeCache.txt" ] && command -v ninja > /dev/null && generator=(-G Ninja)
mkdir -p "$asan"
rm -rf "$work" && mkdir -p "$work"
step configure "$work/configure.log" cmake -S "$CLIC_ROOT" -B "$asan" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCLIC_SANITIZE=ON \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 "$@" || finish
if [ -f "$asan/build.ninja" ]; then
  known=$(ninja -C "$asan" -t targets all | sed -n 's/^\([^:]*\): .*/\1/p')
else
  known=$(cmake --build "$asan" --target help | sed -n 's/^\.\.\. \([^ ]*\).*/\1/p')
fi
for t in $targets; do
  grep -qx "$t" <<< "$known" || { echo "sanitize.sh: '$t' is not a target of the project" >&2; failed+=("$t"); }
done
[ ${#failed[@]} = 0 ] || finish
# shellcheck disable=SC2086
step build "$work/build.log" cmake --build "$asan" --parallel "$jobs" --target $targets || finish

bin="$asan/devel/lib/clic"
if step simulate "$work/simulate.log" "$bin/clic_simulate" --layout viral --scene hall --motion drone \
     --duration 8 --lidars 1 --no-camera --seed 4 --dropout lidar:4:1 --dropout imu:6:0.3 --out "$work/seq"; then
  if step offline "$work/offline.log" "$bin/clic_offline" --config "$CLIC_ROOT/config/viral/clio.yaml" \
       --bag "$work/seq/sequence.bag" --out "$work/out"; then
    # 100 Hz from the end of the static initialization (~0.5 s) to the last window: ~730 poses.
    poses=$(grep -vc '^#' "$work/out/trajectory.tum" 2>/dev/null || true)
    poses=${poses:-0}
    if [ "$poses" -lt 600 ] || [ "$poses" -gt 800 ]; then
      echo "sanitize.sh: trajectory.tum has $poses poses (expected 600-800)" >&2
      failed+=("offline:poses")
    fi
  fi
fi
for t in $targets; do
  [ -x "$asan/test_bin/$t" ] || continue
  # shellcheck disable=SC2086
  step "$t" "$work/$t.log" "$asan/test_bin/$t" ${test_args[$t]:-} || true
done
finish
