#!/usr/bin/env bash
# End-to-end checks of `lambert radiosity`: the furnace solution in patches.csv, solution.json,
# the baked PLY, --ff with the matrix `formfactor` wrote, and bad matrices.
set -u
lambert=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$lambert" radiosity furnace_box --max-edge 0.5 --method rays --samples 1024 --closure scale --solver gauss-seidel -o "$dir/out" -q \
  || fail "furnace run"
[ "$(head -1 "$dir/out/patches.csv")" = "id,surface,area,B_r,B_g,B_b,E_r,E_g,E_b,rho_r,rho_g,rho_b" ] || fail "patches.csv header"
awk -F, 'NR > 1 { for (c = 4; c <= 6; ++c) { d = $c - 2; if (d < -2e-6 || d > 2e-6) exit 1 } }' "$dir/out/patches.csv" \
  || fail "furnace B is not E/(1 - rho) = 2: $(sed -n 2p "$dir/out/patches.csv")"
grep -q '"converged": true' "$dir/out/solution.json" || fail "solution.json: not converged"
grep -q '"residual_history"' "$dir/out/solution.json" || fail "solution.json: no residual history"
head -c 3 "$dir/out/baked.ply" | grep -q ply || fail "baked.ply"

# --solver hierarchical: the furnace on every input patch and leaf, the solution record, the leaves.
"$lambert" radiosity furnace_box --solver hierarchical --epsilon 1e-2 --tol 1e-8 -o "$dir/hier" -q || fail "hierarchical furnace run"
[ "$(head -1 "$dir/hier/patches.csv")" = "id,surface,area,B_r,B_g,B_b,E_r,E_g,E_b,rho_r,rho_g,rho_b" ] || fail "hierarchical patches.csv header"
[ "$(wc -l < "$dir/hier/patches.csv")" -eq 7 ] || fail "hierarchical patches.csv: expected the 6 input patches"
awk -F, 'NR > 1 { for (c = 4; c <= 6; ++c) { d = $c - 2; if (d < -1e-6 || d > 1e-6) exit 1 } }' "$dir/hier/patches.csv" \
  || fail "hierarchical furnace B is not 2: $(sed -n 2p "$dir/hier/patches.csv")"
[ "$(head -1 "$dir/hier/elements.csv")" = "id,patch,surface,area,cx,cy,cz,B_r,B_g,B_b" ] || fail "elements.csv header"
awk -F, 'NR > 1 { d = $8 - 2; if (d < -1e-6 || d > 1e-6) exit 1 } END { if (NR < 8) exit 1 }' "$dir/hier/elements.csv" \
  || fail "hierarchical furnace leaves: B is not 2, or no patch was split"
for key in '"solver": "hierarchical"' '"converged": true' '"closure_scaled": true' '"cluster_cluster"' '"error_estimate"' '"epsilon"'; do
  grep -q "$key" "$dir/hier/solution.json" || fail "solution.json lacks $key"
done
grep -q '"peak_resident"' "$dir/hier/timings.json" || fail "timings.json lacks the peak memory"
head -c 3 "$dir/hier/baked.ply" | grep -q ply || fail "hierarchical baked.ply"

# --ff: the matrix formfactor writes, for the same mesh, gives the same B as computing it in the run.
"$lambert" formfactor cornell --max-edge 150 --method rays --samples 1024 -o "$dir/F.mtx" -q || fail "formfactor"
"$lambert" radiosity cornell --max-edge 150 --method rays --samples 1024 -o "$dir/a" -q || fail "radiosity"
"$lambert" radiosity cornell --max-edge 150 --ff "$dir/F.mtx" -o "$dir/b" -q || fail "radiosity --ff"
paste -d, "$dir/a/patches.csv" "$dir/b/patches.csv" | awk -F, 'NR > 1 { for (c = 4; c <= 6; ++c) { d = $c - $(c + 12); if (d < -1e-9 * $c || d > 1e-9 * $c) exit 1 } }' \
  || fail "--ff gives a different solution"

# Bad matrices and scenes: one line naming the place, exit status 1.
expect_error() {  # expect_error PATTERN ARGS...
  local pattern=$1; shift
  local err
  err=$("$lambert" "$@" 2>&1 >/dev/null) && fail "accepted: $*"
  [[ $err == $pattern ]] || fail "message for $*: $err"
}
expect_error "*F.mtx: error: * matrix, but the scene has * radiating patches*" radiosity cornell --max-edge 100 --ff "$dir/F.mtx" -o "$dir/c"
printf '%%%%MatrixMarket matrix coordinate real general\n2 2 2\n1 2 0.5\n2 1 -0.25\n' > "$dir/neg.mtx"
expect_error "*neg.mtx:4: error: negative form factor*" radiosity parallel_squares --ff "$dir/neg.mtx" -o "$dir/c"
printf '%%%%MatrixMarket matrix coordinate real general\n2 2 2\n1 2 1.5\n2 1 0.2\n' > "$dir/big.mtx"
expect_error "*big.mtx: error: row 1 sums to 1.5*" radiosity parallel_squares --ff "$dir/big.mtx" -o "$dir/c"
expect_error "*no_emitter.json: error: no surface emits light*" radiosity "$(dirname "$0")/../bad_input/no_emitter.json" -o "$dir/c"
# A --max-edge typo on a scene in mm (~10^12 patches) stops before meshing, in every command that
# meshes, naming the count and the flags, and leaves nothing behind.
for cmd in "mesh cornell --max-edge 0.001 -o $dir/typo.ply" "formfactor cornell --max-edge 0.001 -o $dir/typo.mtx" \
           "radiosity cornell --max-edge 0.001 -o $dir/typo" "pathtrace cornell --max-edge 0.001 --patch-estimates -o $dir/typo.exr"; do
  # shellcheck disable=SC2086
  expect_error "*--max-edge 0.001 (mm) asks for about *e+12 patches*budget*--max-edge*--patches*--max-memory*" $cmd
done
[ -z "$(ls "$dir" | grep typo)" ] || fail "the patch-count guard left $(ls "$dir" | grep typo)"
# A dense path that cannot fit stops before its form factors, pointing to the hierarchy, and leaves no directory.
expect_error "*the dense path for 1[0-9][0-9][0-9][0-9] patches*--solver hierarchical*" radiosity cornell --max-edge 20 --solver direct --max-memory 1 -o "$dir/d"
[ ! -e "$dir/d" ] || fail "the dense path's memory error left $dir/d"
# OUTDIR: missing parents are made; an existing file is refused by name and left as it was.
"$lambert" radiosity parallel_squares --max-edge 0.5 -o "$dir/new/nested/out" -q 2>/dev/null || fail "nested OUTDIR"
[ -f "$dir/new/nested/out/patches.csv" ] || fail "nested OUTDIR: no patches.csv"
echo keep > "$dir/afile"
expect_error "*afile: error: exists and is not a directory*" radiosity parallel_squares --max-edge 0.5 -o "$dir/afile"
[ "$(cat "$dir/afile")" = keep ] || fail "the refused OUTDIR file was changed"
# --solver auto says what it chose.
err=$("$lambert" radiosity furnace_box --max-edge 0.5 --method rays --samples 64 -o "$dir/e" 2>&1 >/dev/null) || fail "auto run"
[[ $err == *"--solver auto chose direct"* ]] || fail "auto did not say its choice: $err"
# Stochastic: patches.csv with standard errors, the furnace's B = 2 within 5σ on every patch, and
# --target-error reached as solution.json records it.
"$lambert" radiosity furnace_box --max-edge 0.5 --solver stochastic-jacobi --target-error 0.002 --ray-batches 16 --rays 400000 \
  -o "$dir/sj" -q || fail "stochastic-jacobi --target-error"
head -1 "$dir/sj/patches.csv" | grep -q ',stderr_r,stderr_g,stderr_b$' || fail "stochastic patches.csv lacks stderr_r,g,b"
awk -F, 'NR > 1 { if (!($13 > 0) || ($4 - 2) > 5 * $13 || (2 - $4) > 5 * $13) exit 1 }' "$dir/sj/patches.csv" \
  || fail "a furnace patch lies beyond 5 sigma of B = 2 (or has no sigma)"
python3 - "$dir/sj/solution.json" <<'PY' || fail "stochastic solution.json"
import json, sys
j = json.load(open(sys.argv[1]))
s = j["stochastic"]
assert j["solver"] == "stochastic-jacobi" and j["converged"], j
assert s["error_estimate"] <= 0.002 and s["batches"] >= 16 and s["closed"], s
assert len(s["error_estimate_history"]) == s["batches"] - 1, s
PY
"$lambert" radiosity cornell --max-edge 150 --solver random-walk --rays 200000 -o "$dir/rw" -q || fail "random-walk"
grep -q '"method": "random-walk"' "$dir/rw/solution.json" || fail "random-walk solution.json"
expect_error "*--ff: error: solver stochastic-jacobi shoots rays and uses no form-factor matrix*" \
  radiosity cornell --max-edge 150 --solver stochastic-jacobi --ff "$dir/F.mtx" -o "$dir/f"
[ ! -e "$dir/f" ] || fail "the --ff error left $dir/f"
# A target the batches cannot reach: an error exit that says so, and nothing written (one rule
# for every solver); with --keep-partial the result, marked "converged": false, and still exit 1.
expect_error "*did not reach --target-error*nothing written*" radiosity furnace_box --max-edge 0.5 --solver random-walk --target-error 1e-9 \
  --rays 20000 --ray-batches 2 --max-batches 4 -o "$dir/g"
[ ! -e "$dir/g" ] || fail "a run that missed its target left $dir/g"
cat > "$dir/grey.json" <<'JSON'
{ "surfaces": [ { "name": "box", "material": { "rho": 0.999999, "E": 1 }, "type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "normals": "inward" } ] }
JSON
err=$("$lambert" radiosity "$dir/grey.json" --max-edge 0.5 --solver jacobi --max-iterations 50 -o "$dir/grey" 2>&1) && fail "jacobi at rho 0.999999 converged in 50 sweeps"
[[ $err == *"warning: rho up to 0.999999: solver jacobi needs about 1.38e+07 sweeps"*"--solver direct"* ]] || fail "no warning before sweeping: $err"
[[ $err == *"did not reach --tol"*"nothing written"* ]] || fail "jacobi's shortfall: $err"
[ ! -e "$dir/grey" ] || fail "a run that missed --tol left $dir/grey"
"$lambert" radiosity "$dir/grey.json" --max-edge 0.5 --solver jacobi --max-iterations 50 --keep-partial -o "$dir/grey" -q 2>/dev/null &&
  fail "--keep-partial made a short run exit 0"
grep -q '"converged": false' "$dir/grey/solution.json" || fail "--keep-partial: no solution marked converged: false"
# The matrix-free solvers are told before they start too: the stochastic ones' walks and
# iterations (ρ^k of the power left after k) and the hierarchy's sweeps; the hierarchy stops
# refining once a loose solve runs out of sweeps, so the error comes in seconds.
for s in random-walk stochastic-jacobi hierarchical; do
  err=$("$lambert" radiosity "$dir/grey.json" --max-edge 0.5 --solver $s -o "$dir/grey_$s" 2>&1) && fail "$s at rho 0.999999 converged"
  case $s in
    random-walk) need="needs about 1.38e+07 bounces per particle, more than its 100000" ;;
    stochastic-jacobi) need="needs about 1.38e+07 incremental iterations, more than its 10000" ;;
    hierarchical) need="needs about 1.38e+07 sweeps to reach --tol 1e-06" ;;
  esac
  [[ $err == *"warning: rho up to 0.999999: solver $s $need"*"--solver direct"* ]] || fail "no warning before $s: $err"
  [[ $err == *"error: solver $s"*"nothing written"* ]] || fail "$s's shortfall: $err"
  [ ! -e "$dir/grey_$s" ] || fail "$s's short run left $dir/grey_$s"
done
# The hierarchy at rho 0.99 converges (its first pass's links sum to more than 1/rho per leaf:
# unscaled, the sweeps diverged) to B = E / (1 - rho) = 100.
sed 's/0.999999/0.99/' "$dir/grey.json" > "$dir/grey99.json"
"$lambert" radiosity "$dir/grey99.json" --max-edge 0.5 --solver hierarchical -o "$dir/grey99" -q || fail "hierarchical at rho 0.99"
python3 - "$dir/grey99/patches.csv" <<'PY' || fail "hierarchical at rho 0.99: B is not 100"
import csv, sys
B = [float(r["B_r"]) for r in csv.DictReader(open(sys.argv[1]))]
assert B and all(abs(b / 100 - 1) < 1e-5 for b in B), (min(B), max(B))
PY
mkdir "$dir/kept"
"$lambert" radiosity "$dir/grey.json" --max-edge 0.5 --solver hierarchical --max-iterations 2 -o "$dir/kept" -q 2>/dev/null && fail "hierarchical in 2 sweeps"
[ -d "$dir/kept" ] || fail "a directory that existed before the run was removed"
echo "ok radiosity cli"
