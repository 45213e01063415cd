#!/usr/bin/env bash
# Sets everything up and runs the default pipeline on datasets/wam-touch3.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/setup.sh" "$here/build"
cd "$here"
./build/bin/demoplan run --dataset datasets/wam-touch3 --workdir work "$@"
echo "open $here/work/report/index.html"
