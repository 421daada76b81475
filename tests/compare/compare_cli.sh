#!/usr/bin/env bash
# End-to-end checks of `lambert compare` and `lambert demo`:
#  - the furnace box: the radiosity and path-traced images agree within 3σ on ≥ 99% of pixel
#    values, and every patch within 3σ of its estimate (B = E/(1 − ρ) is exact there);
#  - a stochastic solver on the furnace: its standard errors in the z-scores;
#  - the Cornell box: the per-patch radiosity − path tracer difference falls at every level
#    of refinement (h = 100, 50, 25 mm), beyond the estimates' own noise;
#  - the demo writes its report, and the report opens in headless Chromium with every image;
#  - large: the Cornell box at more than 10^5 patches, solved hierarchically, against the path
#    tracer's per-patch estimates: the share of patch values within 3σ, the RMS z-score and the
#    relative RMS difference beyond the estimates' own noise, within stated bounds.
# Usage: compare_cli.sh LAMBERT [demo | large]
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

if [ "${2:-}" = large ]; then
  "$lambert" compare cornell --max-edge 6.3 --levels 1 --solver hierarchical --resolution 64 64 --spp 16 --batches 4 \
    --patch-samples 256 --steps 2 --reference-spp 16 --no-report -o "$dir/large" -q || fail "compare cornell at 1e5 patches"
  "$py" - "$dir/large/metrics.json" <<'PY' || fail "cornell at 1e5 patches: the hierarchy and the path tracer disagree"
import json, sys
m = json.load(open(sys.argv[1]))
p, level = m["patches"], m["refinement"]["levels"][0]
print("patches:", p["patches"], "within 3 sigma:", p["within_3sigma"], "relative RMS difference:", p["relative_rms_difference"],
      "noise:", p["relative_rms_noise"], "rms z:", p["rms_z"], "links:", level["hierarchical"]["links"]["total"])
ok = p["patches"] >= 100000 and level["solver"] == "hierarchical"
# The hierarchy at its default epsilon errs by a few tenths of a percent (links near the edges
# and in the shadows), more than the estimates' noise here (0.43 %), so the z-scores spread
# wider than N(0, 1). What is asserted: the share within 3 sigma and the RMS z that such an
# error gives (0.93 and 1.7 measured; 0.95 and 4.1 when light leaked into the floor under the
# blocks), and the difference beyond the noise under 1 % of B (0.52 % measured).
ok = ok and p["within_3sigma"] >= 0.9 and p["rms_z"] <= 2.5 and p["relative_discretisation_error"] <= 0.01
sys.exit(0 if ok else 1)
PY
  echo "ok compare at 1e5 patches"
  exit 0
fi

# A solve that misses --tol is an error here too, warned about before it starts, and leaves
# nothing (not even the output directory the run made): rho 0.999999 and 50 Jacobi sweeps.
cat > "$dir/grey.json" <<'JSON'
{ "surfaces": [ { "name": "box", "material": { "rho": 0.999999, "E": 1 }, "type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "normals": "inward" } ],
  "camera": { "position": [0.5, 0.1, 0.5], "look_at": [0.5, 1, 0.5], "up": [0, 0, 1], "fov_y_deg": 90, "resolution": [16, 16] } }
JSON
err=$("$lambert" compare "$dir/grey.json" --max-edge 0.5 --solver jacobi --max-iterations 50 --levels 1 -o "$dir/grey" -q 2>&1) &&
  fail "compare at rho 0.999999 with 50 sweeps exited 0"
[[ $err == *"warning: level 0: rho up to 0.999999: solver jacobi needs about 1.38e+07 sweeps"*"--solver direct"* ]] || fail "compare: no warning: $err"
[[ $err == *"error: solver jacobi did not converge at level 0 (--tol 1e-06 not reached in --max-iterations); nothing written"* ]] ||
  fail "compare's shortfall: $err"
[ ! -e "$dir/grey" ] || fail "compare's short run left $dir/grey"

# Furnace: 64 batches of 8 samples, so that the batch σ is itself accurate (t with 63 degrees of
# freedom leaves 0.4% outside 3σ).
"$lambert" compare furnace_box --max-edge 0.5 --method rays --resolution 64 64 --spp 512 --batches 64 --levels 1 --steps 3 \
  -o "$dir/furnace" -q || fail "compare furnace_box"
share=$(json "$dir/furnace/metrics.json" "m['image']['within_3sigma']")
"$py" -c "import sys; sys.exit(0 if $share >= 0.99 else 1)" || fail "furnace: only $share of pixel values within 3 sigma"
share=$(json "$dir/furnace/metrics.json" "m['patches']['within_3sigma']")
"$py" -c "import sys; sys.exit(0 if $share >= 0.99 else 1)" || fail "furnace: only $share of patch values within 3 sigma"
bash "$here/check_report.sh" "$dir/furnace/report.html" 7 || fail "furnace report in Chromium"

# A stochastic solver: its own standard errors join the path tracer's in every patch z-score
# (72 values; P(|z| > 3) is at most 1 % for either's t, so 4 or more outside would be a 0.5 % event).
"$lambert" compare furnace_box --max-edge 0.5 --solver stochastic-jacobi --rays 200000 --resolution 16 16 --spp 16 --batches 4 \
  --levels 1 --steps 2 --reference-spp 16 --no-report -o "$dir/stochastic" -q || fail "compare furnace_box --solver stochastic-jacobi"
"$py" - "$dir/stochastic/metrics.json" "$dir/stochastic/patches.csv" <<'PY' || fail "furnace, stochastic-jacobi: patches outside 3 sigma, or no record"
import csv, json, sys
m = json.load(open(sys.argv[1]))
level = m["refinement"]["levels"][0]
rows = list(csv.DictReader(open(sys.argv[2])))
print("stochastic furnace: within 3 sigma", m["patches"]["within_3sigma"], "error estimate", level["stochastic"]["error_estimate"])
ok = level["solver"] == "stochastic-jacobi" and level["stochastic"]["batches"] == 8
ok = ok and all(float(r["stderr_radiosity_g"]) > 0 for r in rows) and m["patches"]["within_3sigma"] >= 1 - 3.5 / 72
sys.exit(0 if ok else 1)
PY

# Cornell under refinement: the difference falls from level to level, and so does its part
# beyond the noise (discretisation).
"$lambert" compare cornell --max-edge 100 --levels 3 --method rays --solver gauss-seidel --resolution 48 48 --spp 16 --batches 4 --patch-samples 1024 \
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
