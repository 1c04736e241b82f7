#!/usr/bin/env bash
# THE test command: installs what is missing (scripts/setup.sh), builds, runs every test with CTest,
# prints the summary, then runs the AddressSanitizer + UndefinedBehaviorSanitizer step
# (scripts/sanitize.sh: its own build in ${CLIC_BUILD_DIR}_asan) and exits non-zero if either failed.
#   scripts/test.sh [ctest args...]      e.g. -R Spline, -L unit
# Environment: CLIC_SKIP_SETUP=1 skips the install step; CLIC_SKIP_SANITIZE=1 skips the sanitizer
# step; see scripts/build.sh for build variables.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
bash "$here/build.sh"
source "$here/env.sh"
cd "$CLIC_BUILD_DIR"
ctest_rc=0 sanitize_rc=0
ctest --output-on-failure -j"${CLIC_JOBS:-$(nproc)}" "$@" || ctest_rc=$?
if [ "${CLIC_SKIP_SANITIZE:-0}" != 1 ]; then
  bash "$here/sanitize.sh" || sanitize_rc=$?
fi
if [ "$ctest_rc" != 0 ] || [ "$sanitize_rc" != 0 ]; then
  echo "test.sh: FAILED (ctest exit $ctest_rc, sanitize.sh exit $sanitize_rc)" >&2
  exit 1
fi
