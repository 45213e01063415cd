#!/usr/bin/env bash
# Sets everything up, builds, and runs the whole test suite through ctest.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/setup.sh" "$here/build"
cd "$here/build"
# Tests labelled `long` (the full-size acceptance sets, minutes each) are
# left out; run them with `ctest -L long` in build/.
ctest --output-on-failure -j "$(nproc)" --timeout 900 -LE long "$@"
