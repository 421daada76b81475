#!/usr/bin/env bash
# Ctrl-C (SIGINT) and SIGTERM during long runs: the process stops within a second, exits with
# status 130, and leaves nothing under the requested output names (no temporary files either),
# unless `pathtrace --keep-partial`, which writes the complete batches marked partial.
set -u
lambert=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# Within a second; sanitizer builds, several times slower, set LAMBERT_STOP_MS higher.
limit_ms=${LAMBERT_STOP_MS:-1000}

# interrupt SIGNAL OUTDIR ARGS...: runs lambert ARGS for DELAY (1.5) s, sends SIGNAL, checks the exit.
# DELAY must outlast the setup before the first row: a signal there gives --keep-partial nothing to
# keep, and the watchdog stops the run 0.6 s later if the setup is still going (sanitizer builds).
interrupt() {
  local signal=$1 out=$2; shift 2
  mkdir -p "$out"
  "$lambert" "$@" -q 2> "$out.stderr" &
  local pid=$!
  sleep "${DELAY:-1.5}"
  kill -0 "$pid" 2>/dev/null || fail "$* finished before the signal; make it longer"
  local t0; t0=$(date +%s%N)
  kill -s "$signal" "$pid"
  wait "$pid"
  local status=$? t1; t1=$(date +%s%N)
  local ms=$(( (t1 - t0) / 1000000 ))
  [ "$status" = 130 ] || fail "$* after $signal: exit status $status (expected 130): $(cat "$out.stderr")"
  [ "$ms" -le "$limit_ms" ] || fail "$* took $ms ms to stop after $signal (limit $limit_ms ms)"
  echo "  $signal stopped '$1 ${2:-}' in $ms ms"
}

interrupt INT "$dir/pt" pathtrace cornell --spp 1000000 --resolution 128 128 -o "$dir/pt/image.exr"
[ -z "$(ls -A "$dir/pt")" ] || fail "pathtrace left files: $(ls -A "$dir/pt")"

# The furnace box meshes into grids at once (no CGAL remeshing, which has no interruption point
# inside one face and is slow under AddressSanitizer), into a matrix quick to free on the way out.
interrupt TERM "$dir/ff" formfactor furnace_box --max-edge 0.05 --samples 1024 -o "$dir/ff/F.mtx" --csv "$dir/ff/patches.csv"
[ -z "$(ls -A "$dir/ff")" ] || fail "formfactor left files: $(ls -A "$dir/ff")"

interrupt INT "$dir/rad" radiosity furnace_box --max-edge 0.05 --samples 1024 -o "$dir/rad/out"
[ -z "$(ls -A "$dir/rad/out" 2>/dev/null)" ] || fail "radiosity left files: $(ls -A "$dir/rad/out")"

interrupt TERM "$dir/sj" radiosity furnace_box --max-edge 0.05 --solver stochastic-jacobi --rays 4000000000 -o "$dir/sj/out"
[ -z "$(ls -A "$dir/sj/out" 2>/dev/null)" ] || fail "radiosity --solver stochastic-jacobi left files: $(ls -A "$dir/sj/out")"

interrupt INT "$dir/cmp" compare furnace_box --max-edge 0.05 --samples 1024 -o "$dir/cmp/out"
[ -z "$(ls -A "$dir/cmp/out" 2>/dev/null)" ] || fail "compare left files: $(ls -A "$dir/cmp/out")"

# --keep-partial: the complete batches are written, and marked.
interrupt INT "$dir/kp" pathtrace cornell --spp 1000000 --batches 100000 --resolution 64 64 --keep-partial -o "$dir/kp/image.exr"
[ -s "$dir/kp/image.exr" ] || fail "--keep-partial wrote no image"
grep -q '"partial": true' "$dir/kp/image.json" || fail "--keep-partial: image.json not marked partial"
iinfo -v "$dir/kp/image.exr" | grep -q "lambert:partial" || fail "--keep-partial: the EXR is not marked partial"
# A dense LU (n = 3750, about 10 s, after 1 s of form factors) has no point to stop at: the
# watchdog ends the process 0.6 s after the signal.
DELAY=4 interrupt INT "$dir/lu" radiosity furnace_box --max-edge 0.04 --method rays --samples 64 --solver direct -o "$dir/lu/out"
[ -z "$(ls -A "$dir/lu/out" 2>/dev/null)" ] || fail "radiosity (direct) left files: $(ls -A "$dir/lu/out")"

interrupt INT "$dir/kpf" formfactor furnace_box --max-edge 0.05 --samples 1024 --keep-partial -o "$dir/kpf/F.mtx"
grep -q "lambert:partial interrupted: [0-9]* of 2400 rows computed" "$dir/kpf/F.mtx" || fail "formfactor --keep-partial: no partial marker"
interrupt INT "$dir/kpr" radiosity furnace_box --max-edge 0.05 --samples 1024 --keep-partial -o "$dir/kpr/out"
grep -q "lambert:partial interrupted: [0-9]* of 2400 rows computed" "$dir/kpr/out/F.partial.mtx" || fail "radiosity --keep-partial: no F.partial.mtx"
# adaptive computes each pair once, for rows i < j, and mirrors it: the rows kept are a prefix
# 1 … k (row k needs rows 1 … k − 1 for its entries left of the diagonal), and no other row
# holds entries.
interrupt INT "$dir/kpa" formfactor furnace_box --max-edge 0.05 --method adaptive --keep-partial -o "$dir/kpa/F.mtx"
k=$(sed -n 's/^% lambert:partial interrupted: \([0-9]*\) of 2400 rows computed.*/\1/p' "$dir/kpa/F.mtx")
[ -n "$k" ] || fail "adaptive --keep-partial: no partial marker"
[ "$k" = 0 ] || [ "$(grep -A1 'Rows computed' "$dir/kpa/F.mtx" | sed -n 2p | awk '{ print $2 }')" = 1 ] \
  || fail "adaptive --keep-partial: rows do not start at 1"
grep -v '^%' "$dir/kpa/F.mtx" | awk -v k="$k" 'NR > 1 && $1 > k { exit 1 }' || fail "adaptive --keep-partial: entries beyond row $k"
[ "$(ls -A "$dir/kpr/out")" = F.partial.mtx ] || fail "radiosity --keep-partial wrote more: $(ls -A "$dir/kpr/out")"
echo "ok interrupt"
