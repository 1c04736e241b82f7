#!/usr/bin/env bash
# THE test command: installs what is missing (scripts/setup.sh), builds, runs every test with CTest,
# prints the summary and exits non-zero on any failure.
#   scripts/test.sh [ctest args...]      e.g. -R Spline, -L unit
# Environment: CLIC_SKIP_SETUP=1 skips the install step; see scripts/build.sh for build variables.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ "${CLIC_SKIP_SETUP:-0}" = 1 ] || bash "$here/setup.sh"
bash "$here/build.sh"
source "$here/env.sh"
cd "$CLIC_BUILD_DIR"
ctest --output-on-failure -j"${CLIC_JOBS:-$(nproc)}" "$@"
