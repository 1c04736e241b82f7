#!/usr/bin/env bash
# THE test command: installs what is missing (scripts/setup.sh), builds, runs every test with CTest
# (labels unit, integration, ros, tool, lint; docs/testing.md), prints the summary, then runs the
# AddressSanitizer + UndefinedBehaviorSanitizer step (scripts/sanitize.sh) and exits non-zero if
# either failed.
#   bash scripts/test.sh [--quick] [ctest args...]      e.g. -R Spline, -L integration
#   --quick: the unit tests only (label unit), no sanitizer step: the inner loop.
# Environment: CLIC_SKIP_SETUP=1 skips the install step; CLIC_SKIP_SANITIZE=1 skips the sanitizer
# step; see scripts/build.sh for build variables.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
quick=0
ctest_args=()
for a in "$@"; do
  if [ "$a" = --quick ]; then quick=1; else ctest_args+=("$a"); fi
done
set --
t0=$SECONDS
phases=()
# phase NAME: the time since the previous phase, for the summary line.
t_phase=$SECONDS
phase() { phases+=("$1 $((SECONDS - t_phase)) s"); t_phase=$SECONDS; }
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
phase setup
# Everything the tests use (not the benchmarks); the quick mode only the unit tests' binaries.
build_args=(--target all)
[ "$quick" = 1 ] && build_args=(--target clic_unit_tests)
bash "$here/build.sh" "${build_args[@]}"
phase build
source "$here/env.sh"
cd "$CLIC_BUILD_DIR"
ctest_rc=0 sanitize_rc=0
[ "$quick" = 1 ] && ctest_args=(-L '^unit$' ${ctest_args[@]+"${ctest_args[@]}"})
ctest --output-on-failure -j"${CLIC_JOBS:-$(nproc)}" ${ctest_args[@]+"${ctest_args[@]}"} || ctest_rc=$?
phase ctest
if [ "$quick" = 0 ] && [ "${CLIC_SKIP_SANITIZE:-0}" != 1 ]; then
  bash "$here/sanitize.sh" || sanitize_rc=$?
  phase sanitize
fi
times=$(printf '%s, ' "${phases[@]}")
if [ "$ctest_rc" != 0 ] || [ "$sanitize_rc" != 0 ]; then
  echo "test.sh: FAILED after $((SECONDS - t0)) s (${times%, }; ctest exit $ctest_rc, sanitize.sh exit $sanitize_rc)" >&2
  exit 1
fi
echo "test.sh: passed in $((SECONDS - t0)) s (${times%, })"
