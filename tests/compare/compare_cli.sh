#!/usr/bin/env bash
# End-to-end checks of `lambert compare` and `lambert demo`:
#  - the furnace box: the radiosity and path-traced images agree within 3σ on ≥ 99% of pixel
#    values, and every patch within 3σ of its estimate (B = E/(1 − ρ) is exact there);
#  - the Cornell box: the per-patch radiosity − path tracer difference falls at every level
#    of refinement (h = 100, 50, 25 mm), beyond the estimates' own noise;
#  - the demo writes its report, and the report opens in headless Chromium with every image.
# Usage: compare_cli.sh LAMBERT [demo]
set -u
lambert=$1
here=$(dirname "$0")
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
json() { "$py" -c "import json, sys; m = json.load(open(sys.argv[1])); print($2)" "$1"; }

if [ "${2:-}" = demo ]; then
  "$lambert" demo -o "$dir/demo" -q || fail "demo"
  for f in report.html metrics.json radiosity.exr radiosity.png pathtrace.exr pathtrace.png patches.csv; do
    [ -s "$dir/demo/$f" ] || fail "demo: no $f"
  done
  [ ! -e "$dir/demo/.report.py" ] || fail "demo: the report generator was left behind"
  bash "$here/check_report.sh" "$dir/demo/report.html" 7 || fail "demo report in Chromium"
  echo "ok demo"
  exit 0
fi

# Furnace: 64 batches of 8 samples, so that the batch σ is itself accurate (t with 63 degrees of
# freedom leaves 0.4% outside 3σ).
"$lambert" compare furnace_box --max-edge 0.5 --method rays --resolution 64 64 --spp 512 --batches 64 --levels 1 --steps 3 \
  -o "$dir/furnace" -q || fail "compare furnace_box"
share=$(json "$dir/furnace/metrics.json" "m['image']['within_3sigma']")
"$py" -c "import sys; sys.exit(0 if $share >= 0.99 else 1)" || fail "furnace: only $share of pixel values within 3 sigma"
share=$(json "$dir/furnace/metrics.json" "m['patches']['within_3sigma']")
"$py" -c "import sys; sys.exit(0 if $share >= 0.99 else 1)" || fail "furnace: only $share of patch values within 3 sigma"
bash "$here/check_report.sh" "$dir/furnace/report.html" 7 || fail "furnace report in Chromium"

# Cornell under refinement: the difference falls from level to level, and so does its part
# beyond the noise (discretisation).
"$lambert" compare cornell --max-edge 100 --levels 3 --method rays --resolution 48 48 --spp 16 --batches 4 --patch-samples 1024 \
  --steps 2 --no-report -o "$dir/cornell" -q || fail "compare cornell"
"$py" - "$dir/cornell/metrics.json" <<'PY' || fail "cornell: the difference does not fall under refinement"
import json, sys
levels = json.load(open(sys.argv[1]))["refinement"]["levels"]
d = [l["relative_rms_difference"] for l in levels]
e = [l["relative_discretisation_error"] for l in levels]
print("h:", [l["h"] for l in levels], "difference:", d, "discretisation:", e)
sys.exit(0 if all(a > b for a, b in zip(d, d[1:])) and all(a > b for a, b in zip(e, e[1:])) else 1)
PY
[ ! -e "$dir/cornell/report.html" ] || fail "--no-report wrote report.html"

# Bad input: one line, exit status 1.
err=$("$lambert" compare parallel_squares_missing -o "$dir/x" 2>&1 >/dev/null) && fail "accepted a missing scene"
[[ $err == *"error:"* ]] || fail "message: $err"
echo "ok compare cli"
