#!/usr/bin/env bash
# THE test command: installs what is missing (scripts/setup.sh), builds, runs every test with CTest
# (labels unit, integration, ros, tool, lint; docs/testing.md), prints the summary and exits
# non-zero on any failure.
#   bash scripts/test.sh [--quick | --sanitize] [ctest args...]      e.g. -R Spline, -L integration
#   --quick: the unit tests only (label unit): the inner loop.
#   --sanitize: the AddressSanitizer + UndefinedBehaviorSanitizer step alone (scripts/sanitize.sh:
#     its own -O1 build of the core, the ROS conversions and the simulator, a bag run, the robustness
#     and fuzz cases); CI (.ci/run) runs it after the test command.
# Environment: CLIC_SKIP_SETUP=1 skips the install step; see scripts/build.sh for build variables.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
quick=0 sanitize=0
ctest_args=()
for a in "$@"; do
  case "$a" in
    --quick) quick=1 ;;
    --sanitize) sanitize=1 ;;
    *) ctest_args+=("$a") ;;
  esac
done
set --
t0=$SECONDS
phases=()
# phase NAME: the time since the previous phase, for the summary line.
t_phase=$SECONDS
phase() { phases+=("$1 $((SECONDS - t_phase)) s"); t_phase=$SECONDS; }
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
phase setup
if [ "$sanitize" = 1 ]; then
  rc=0
  bash "$here/sanitize.sh" || rc=$?
  phase sanitize
  times=$(printf '%s, ' "${phases[@]}")
  [ "$rc" = 0 ] || { echo "test.sh --sanitize: FAILED after $((SECONDS - t0)) s (${times%, })" >&2; exit 1; }
  echo "test.sh --sanitize: passed in $((SECONDS - t0)) s (${times%, })"
  exit 0
fi
# Everything the tests use (not the benchmarks); the quick mode only the unit tests' binaries.
build_args=(--target all)
[ "$quick" = 1 ] && build_args=(--target clic_unit_tests)
bash "$here/build.sh" "${build_args[@]}"
phase build
source "$here/env.sh"
cd "$CLIC_BUILD_DIR"
# A first run has no measured test costs, and CTest would start the longest tests (~100 s) last:
# the costs of an earlier run (test/ctest_costs.txt) order it; CTest replaces them with its own.
costs="$CLIC_BUILD_DIR/Testing/Temporary/CTestCostData.txt"
if [ ! -f "$costs" ]; then mkdir -p "$(dirname "$costs")" && cp "$here/../test/ctest_costs.txt" "$costs"; fi
ctest_rc=0
[ "$quick" = 1 ] && ctest_args=(-L '^unit$' ${ctest_args[@]+"${ctest_args[@]}"})
ctest --output-on-failure -j"${CLIC_JOBS:-$(nproc)}" ${ctest_args[@]+"${ctest_args[@]}"} || ctest_rc=$?
phase ctest
times=$(printf '%s, ' "${phases[@]}")
if [ "$ctest_rc" != 0 ]; then
  echo "test.sh: FAILED after $((SECONDS - t0)) s (${times%, }; ctest exit $ctest_rc)" >&2
  exit 1
fi
echo "test.sh: passed in $((SECONDS - t0)) s (${times%, })"
