#!/usr/bin/env bash
# The README's first command: install dependencies, build, and run the built-in demo: the
# Cornell box's radiosity against the path tracer, with the report in out/demo/report.html.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
mkdir -p out
build/cli/lambert demo -o out/demo
echo
echo "Report: out/demo/report.html (open it in a browser). Beside it: radiosity.png/.exr and pathtrace.png/.exr"
echo "(the two renders), metrics.json (every figure), patches.csv (per-patch comparison)."
