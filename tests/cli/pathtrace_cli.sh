#!/usr/bin/env bash
# End-to-end checks of `lambert pathtrace`: the files it writes (EXR with variance channels,
# PNG, JSON, patches.csv), the same bytes for 1 and 2 threads, --debug-pixel, --time, and
# bad arguments.
set -u
lambert=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

for integrator in path path-mis naive bdpt; do
  "$lambert" pathtrace cornell --integrator $integrator --spp 8 --batches 4 --resolution 32 32 --threads 1 -q -o "$dir/$integrator-1.exr" \
    || fail "$integrator, 1 thread"
  "$lambert" pathtrace cornell --integrator $integrator --spp 8 --batches 4 --resolution 32 32 --threads 2 -q -o "$dir/$integrator-2.exr" \
    || fail "$integrator, 2 threads"
  cmp -s "$dir/$integrator-1.exr" "$dir/$integrator-2.exr" || fail "$integrator: EXR differs between 1 and 2 threads"
  cmp -s "$dir/$integrator-1.png" "$dir/$integrator-2.png" || fail "$integrator: PNG differs between 1 and 2 threads"
  cmp -s "$dir/$integrator-1.json" "$dir/$integrator-2.json" || fail "$integrator: image.json differs between 1 and 2 threads"
  grep -q '"samples_per_second"' "$dir/$integrator-1.timings.json" || fail "$integrator: no image.timings.json"
done
iinfo "$dir/path-1.exr" | grep -q "6 channel" || fail "EXR without the variance channels: $(iinfo "$dir/path-1.exr")"
iinfo -v "$dir/path-1.exr" | grep -q "variance.R" || fail "EXR channel names"

# Patch estimates: radiosity's columns plus the standard errors.
"$lambert" pathtrace furnace_box --max-edge 0.5 --patch-estimates --patch-samples 64 --spp 4 -q -o "$dir/pe/image.exr" 2>/dev/null \
  && fail "wrote into a missing directory?"
mkdir -p "$dir/pe"
"$lambert" pathtrace furnace_box --max-edge 0.5 --patch-estimates --patch-samples 64 --spp 4 -q -o "$dir/pe/image.exr" || fail "patch estimates"
[ "$(head -1 "$dir/pe/patches.csv")" = "id,surface,area,B_r,B_g,B_b,E_r,E_g,E_b,rho_r,rho_g,rho_b,stderr_r,stderr_g,stderr_b" ] \
  || fail "patches.csv header: $(head -1 "$dir/pe/patches.csv")"
[ "$(wc -l < "$dir/pe/patches.csv")" = 25 ] || fail "patches.csv: expected 24 patches"

# The default integrator is path-mis; path, where emitters touch receivers (every edge of the
# furnace), warns (with -q too) and marks its error bars unreliable in image.json and the EXR.
"$lambert" pathtrace furnace_box --spp 4 --resolution 8 8 -q -o "$dir/mis.exr" 2>"$dir/mis.err" || fail "default integrator"
grep -q '"integrator": "path-mis"' "$dir/mis.json" && grep -q '"error_bars_reliable": true' "$dir/mis.json" || fail "default: $(cat "$dir/mis.json")"
[ ! -s "$dir/mis.err" ] || fail "path-mis warned: $(cat "$dir/mis.err")"
"$lambert" pathtrace furnace_box --integrator path --spp 4 --resolution 8 8 -q -o "$dir/lecture.exr" 2>"$dir/lecture.err" || fail "path"
grep -q "warning: integrator path: emitting surfaces touch surfaces that face them (y0 with x0, .*integrator path-mis" "$dir/lecture.err" \
  || fail "path's warning: $(cat "$dir/lecture.err")"
grep -q '"error_bars_reliable": false' "$dir/lecture.json" && grep -q '"error_bars_note": "integrator path: ' "$dir/lecture.json" \
  || fail "path's image.json: $(cat "$dir/lecture.json")"
iinfo -v "$dir/lecture.exr" | grep -q "lambert:variance.*unreliable" || fail "path's EXR: $(iinfo -v "$dir/lecture.exr")"

# --debug-pixel prints the samples and writes nothing.
out=$("$lambert" pathtrace cornell --spp 4 --resolution 32 32 --debug-pixel 5,7) || fail "--debug-pixel"
[[ $out == *"pixel (5, 7)"* && $out == *"mean of the pixel's own samples"* ]] || fail "--debug-pixel output: $out"

# --time renders whole batches until the time is up.
"$lambert" pathtrace cornell --time 0.5 --batches 4 --spp 16 --resolution 16 16 -q -o "$dir/t.exr" 2>/dev/null && fail "--time with --spp accepted"
"$lambert" pathtrace cornell --time 0.5 --batches 4 --resolution 16 16 -q -o "$dir/t.exr" || fail "--time"
grep -q '"batches"' "$dir/t.json" || fail "--time: no batches in t.json"

expect_error() {  # expect_error PATTERN ARGS...
  local pattern=$1; shift
  local err
  err=$("$lambert" "$@" 2>&1 >/dev/null) && fail "accepted: $*"
  [[ $err == $pattern ]] || fail "message for $*: $err"
}
expect_error "*image.png: error: expected an .exr output name*" pathtrace cornell -o "$dir/image.png"
# A film larger than the memory budget stops before allocating, naming the flags.
expect_error "*a 100000 × 100000 film needs * GB*--resolution*--max-memory*" pathtrace cornell --resolution 100000 100000 -o "$dir/huge.exr"
expect_error "*a 2000 × 2000 film needs *--max-memory*" pathtrace cornell --resolution 2000 2000 --max-memory 0.01 -o "$dir/huge.exr"
[ ! -e "$dir/huge.exr" ] || fail "a refused film left its image"
expect_error "*--debug-pixel: error: pixel (40, 1) is outside the 32 × 32 image*" pathtrace cornell --resolution 32 32 --debug-pixel 40,1
cat > "$dir/nocamera.json" <<'JSON'
{ "surfaces": [ { "name": "lamp", "material": { "rho": 0, "E": 1 }, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0] } ] }
JSON
expect_error "*nocamera.json: error: the scene has no camera*" pathtrace "$dir/nocamera.json" -o "$dir/x.exr"
[ ! -e "$dir/x.exr" ] && [ ! -e "$dir/image.png" ] || fail "output left behind by a failed run"
echo "ok pathtrace cli"
