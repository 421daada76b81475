#!/usr/bin/env bash
# lambert formfactor and radiosity under mpirun: the same bytes as one process for 2 and 3 ranks (3
# oversubscribed on two cores), for a sampled method, the symmetric adaptive one, the exact
# hemisphere one and surface matrices (with an enclosure whose rows come from the others), and
# radiosity solved by rank 0 on the gathered F, by jacobi on the ranks' rows, by the stochastic
# solvers on the ranks' shares of the rays, or by the hierarchy on the ranks' subtrees;
# errors printed once with exit status 1; a signal leaves nothing written.
set -uo pipefail
lambert=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
mpi=(mpirun --allow-run-as-root --oversubscribe)

# A patch matrix is streamed to rank 0 from the rows that stay on their ranks (adaptive's rows
# send the entries they give of other rows to those rows' ranks first; the corrections send
# each entry to its transpose's rank, and the closure shares its scale factors each step): F, E
# and the patch CSV with its sky.
same_bytes() {  # same_bytes NAME FORMFACTOR-ARGS... (with -o, --stderr and --csv named by the test)
  local name=$1; shift
  "$lambert" formfactor "$@" -o "$dir/$name-1.mtx" --stderr "$dir/$name-1e.mtx" --csv "$dir/$name-1.csv" -q || fail "$name: one process"
  for k in 2 3; do
    "${mpi[@]}" -np $k "$lambert" formfactor "$@" -o "$dir/$name-$k.mtx" --stderr "$dir/$name-${k}e.mtx" --csv "$dir/$name-$k.csv" \
      2>"$dir/err" || fail "$name: $k ranks: $(cat "$dir/err")"
    cmp -s "$dir/$name-1.mtx" "$dir/$name-$k.mtx" || fail "$name: F differs between 1 process and $k ranks"
    cmp -s "$dir/$name-1e.mtx" "$dir/$name-${k}e.mtx" || fail "$name: E differs between 1 process and $k ranks"
    cmp -s "$dir/$name-1.csv" "$dir/$name-$k.csv" || fail "$name: the patch CSV differs between 1 process and $k ranks"
    grep -q "the rows stayed on their ranks" "$dir/err" || fail "$name: not streamed: $(cat "$dir/err")"
  done
}
same_bytes parallel parallel_squares --max-edge 0.25 --method pairs --samples 64 --seed 3
same_bytes cornell cornell --max-edge 150 --samples 8 --seed 5
same_bytes sparse cornell --max-edge 150 --method rays --samples 256 --storage sparse
same_bytes adaptive furnace_box --max-edge 0.25 --method adaptive --tolerance 1e-4
same_bytes adaptive-sparse furnace_box --max-edge 0.25 --method adaptive --tolerance 1e-4 --storage sparse
same_bytes obstructed obstructed_squares --max-edge 0.25 --method hemisphere --tolerance 1e-4
same_bytes corrected cornell --max-edge 150 --samples 8 --reciprocity average
same_bytes closed furnace_box --max-edge 0.25 --samples 8 --closure scale
same_bytes closed-sparse furnace_box --max-edge 0.25 --method adaptive --tolerance 1e-4 --storage sparse --reciprocity average --closure scale

# Surface matrices: each rank sums its rows per surface, rank 0 adds them in row order as they
# stream in (the sphere's enclosure takes its entries from the others' rows).
for scene in obstructed_squares sphere_interior "cornell --max-edge 150 --method hemisphere" "furnace_box --max-edge 0.25 --closure scale"; do
  "$lambert" formfactor $scene --surfaces -o "$dir/s1.csv" --stderr "$dir/s1e.csv" --csv "$dir/p1.csv" -q || fail "$scene --surfaces"
  "${mpi[@]}" -np 3 "$lambert" formfactor $scene --surfaces -o "$dir/s3.csv" --stderr "$dir/s3e.csv" --csv "$dir/p3.csv" 2>"$dir/err" \
    || fail "$scene --surfaces, 3 ranks"
  grep -q "then summed them as the ranks streamed them" "$dir/err" || fail "$scene --surfaces: not streamed: $(cat "$dir/err")"
  cmp -s "$dir/s1.csv" "$dir/s3.csv" && cmp -s "$dir/s1e.csv" "$dir/s3e.csv" && cmp -s "$dir/s1_areas.csv" "$dir/s3_areas.csv" \
    && cmp -s "$dir/p1.csv" "$dir/p3.csv" || fail "$scene: surface matrix differs between 1 process and 3 ranks"
done

# Rank 0 says how the rows were dealt; the progress and notes come once.
"${mpi[@]}" -np 2 "$lambert" formfactor cornell --max-edge 150 --samples 8 -o "$dir/p.mtx" 2>"$dir/err" >/dev/null || fail "2 ranks, not quiet"
grep -q "2 MPI ranks, rows dealt by estimated cost; rank 0 computes [0-9]* of 219 rows" "$dir/err" || fail "no dealing line: $(cat "$dir/err")"
[ "$(grep -c "219 patches, method hybrid" "$dir/err")" = 1 ] || fail "the summary is not printed once: $(cat "$dir/err")"

# The progress line counts every rank's rows (rank 0 computes about half of them).
"${mpi[@]}" -np 2 "$lambert" formfactor cornell --max-edge 90 -o "$dir/p.mtx" 2>"$dir/err" >/dev/null || fail "2 ranks, progress"
grep -q "form factors (hybrid, rows), 2 ranks: 100% (559/559)" "$dir/err" || fail "no progress line over both ranks: $(cat "$dir/err")"
# Bad input: one line from rank 0, exit status 1, nothing written.
"${mpi[@]}" -np 2 "$lambert" formfactor "$dir/nosuch.json" -o "$dir/x.mtx" 2>"$dir/err" && fail "a missing scene was accepted"
[ "$(grep -c "nosuch.json: error: no such file" "$dir/err")" = 1 ] || fail "bad input not reported once: $(cat "$dir/err")"
[ ! -e "$dir/x.mtx" ] || fail "bad input left an output"
# A memory budget that the same input exceeds on every rank: printed once (by rank 0), exit 1.
"${mpi[@]}" -np 2 "$lambert" formfactor cornell --max-edge 150 --max-memory 0.000001 -o "$dir/x.mtx" 2>"$dir/err" && fail "a budget of 1 kB was accepted"
[ "$(grep -c "more than the 0.0 MB budget" "$dir/err")" = 1 ] || fail "the budget error is not reported once: $(cat "$dir/err")"
[ ! -e "$dir/x.mtx" ] || fail "the budget error left an output"
# radiosity: the ranks share F's rows, rank 0 solves and writes: the same files.
"$lambert" radiosity cornell --max-edge 150 --samples 8 --solver gauss-seidel -o "$dir/r1" -q || fail "radiosity, one process"
"${mpi[@]}" -np 3 "$lambert" radiosity cornell --max-edge 150 --samples 8 --solver gauss-seidel -o "$dir/r3" -q || fail "radiosity, 3 ranks"
for f in patches.csv solution.json image.exr baked.ply; do
  cmp -s "$dir/r1/$f" "$dir/r3/$f" || fail "radiosity: $f differs between 1 process and 3 ranks"
done
# jacobi solves on the ranks' rows of F (never gathered), sharing B each sweep: the same files for
# dense and sparse rows, a sampled and an exact method.
for args in "cornell --max-edge 150 --samples 8" "cornell --max-edge 150 --samples 8 --storage sparse" \
            "obstructed_squares --max-edge 0.1 --method hemisphere" "cornell --max-edge 150 --method adaptive --tolerance 1e-3" \
            "furnace_box --max-edge 0.25 --samples 8 --reciprocity average --closure scale"; do
  rm -rf "$dir/j1" "$dir/j2" "$dir/j3"
  "$lambert" radiosity $args --solver jacobi -o "$dir/j1" -q || fail "jacobi $args: one process"
  for k in 2 3; do
    "${mpi[@]}" -np $k "$lambert" radiosity $args --solver jacobi -o "$dir/j$k" 2>"$dir/err" || fail "jacobi $args, $k ranks: $(cat "$dir/err")"
    grep -q "solver jacobi on the ranks' rows, sharing B each sweep" "$dir/err" || fail "jacobi $args, $k ranks: not on the ranks' rows"
    for f in patches.csv solution.json baked.ply; do
      cmp -s "$dir/j1/$f" "$dir/j$k/$f" || fail "jacobi $args: $f differs between 1 process and $k ranks"
    done
  done
done
# The stochastic solvers share each pass's rays; their tallies, integer sums, are added across
# the ranks: the same files.
for solver in stochastic-jacobi random-walk; do
  rm -rf "$dir/t1" "$dir/t2" "$dir/t3"
  "$lambert" radiosity cornell --max-edge 150 --solver $solver --rays 400000 -o "$dir/t1" -q || fail "$solver: one process"
  for k in 2 3; do
    "${mpi[@]}" -np $k "$lambert" radiosity cornell --max-edge 150 --solver $solver --rays 400000 -o "$dir/t$k" -q 2>"$dir/err" \
      || fail "$solver, $k ranks: $(cat "$dir/err")"
    for f in patches.csv solution.json image.exr; do
      cmp -s "$dir/t1/$f" "$dir/t$k/$f" || fail "$solver: $f differs between 1 process and $k ranks"
    done
  done
done
# The hierarchy: each rank refines and sweeps its run of the patches, the ranks share the splits
# after each pass and B after each sweep: the same files, each pass's line printed once.
for args in "cornell --max-edge 50" "furnace_box --max-edge 0.25" "obstructed_squares --max-edge 0.1"; do
  rm -rf "$dir/h1" "$dir/h2" "$dir/h3"
  "$lambert" radiosity $args --solver hierarchical -o "$dir/h1" -q || fail "hierarchical $args: one process"
  for k in 2 3; do
    "${mpi[@]}" -np $k "$lambert" radiosity $args --solver hierarchical -o "$dir/h$k" 2>"$dir/err" || fail "hierarchical $args, $k ranks: $(cat "$dir/err")"
    [ "$(grep -c "^hierarchical: pass 1:" "$dir/err")" = 1 ] || fail "hierarchical $args, $k ranks: the pass line not printed once: $(cat "$dir/err")"
    for f in patches.csv elements.csv solution.json baked.ply; do
      cmp -s "$dir/h1/$f" "$dir/h$k/$f" || fail "hierarchical $args: $f differs between 1 process and $k ranks"
    done
  done
done
# block-gauss-seidel: gauss-seidel on one process (the same bytes); on 3 ranks its own iterates,
# within what --tol implies of direct's B: ‖ΔB‖ ≤ √n tol ‖E‖ / (1 − ρ_max) per channel, for
# Cornell's 219 patches at --tol 1e-10 under 1e-7 of its largest E.
"$lambert" radiosity cornell --max-edge 150 --samples 8 --solver gauss-seidel -o "$dir/g1" -q || fail "gauss-seidel"
"$lambert" radiosity cornell --max-edge 150 --samples 8 --solver block-gauss-seidel -o "$dir/b1" -q || fail "block-gauss-seidel"
cmp -s "$dir/g1/patches.csv" "$dir/b1/patches.csv" || fail "block-gauss-seidel on one process is not gauss-seidel"
"$lambert" radiosity cornell --max-edge 150 --samples 8 --solver direct -o "$dir/d1" -q || fail "direct"
"${mpi[@]}" -np 3 "$lambert" radiosity cornell --max-edge 150 --samples 8 --solver block-gauss-seidel --tol 1e-10 -o "$dir/b3" 2>"$dir/err" \
  || fail "block-gauss-seidel, 3 ranks: $(cat "$dir/err")"
grep -q "solver block-gauss-seidel on the ranks' rows" "$dir/err" || fail "block-gauss-seidel not on the ranks' rows: $(cat "$dir/err")"
paste -d, "$dir/d1/patches.csv" "$dir/b3/patches.csv" | awk -F, 'NR == 1 { n = NF / 2 } NR > 1 {
    for (c = 4; c <= 6; ++c) { d = $c - $(c + n); if (d < 0) d = -d; if (d > worst) worst = d; if ($(c + 3) > emax) emax = $(c + 3) } }
  END { if (!(worst <= 1e-7 * emax)) { print "block-gauss-seidel on 3 ranks off direct by " worst " (largest E " emax ")"; exit 1 } }' \
  || fail "block-gauss-seidel on 3 ranks does not agree with direct"
# A solver that needs the whole matrix is not run on distributed rows (the library refuses it).
"${mpi[@]}" -np 2 "$lambert" radiosity cornell --max-edge 150 --samples 8 --solver southwell -o "$dir/s2" 2>"$dir/err" || fail "southwell, 2 ranks"
grep -q "rank 0 gathers F and solves" "$dir/err" || fail "southwell under mpirun did not gather F: $(cat "$dir/err")"
# What does not share its work refuses to run K copies of itself.
"${mpi[@]}" -np 2 "$lambert" pathtrace cornell -o "$dir/out/pt.exr" 2>"$dir/err" && fail "pathtrace ran under mpirun -np 2"
[ "$(grep -c "pathtrace: error: runs on one process" "$dir/err")" = 1 ] || fail "pathtrace refusal: $(cat "$dir/err")"
[ ! -e "$dir/out" ] || fail "a refused command wrote under mpirun"

# --keep-partial is refused, saying why; nothing is written.
"${mpi[@]}" -np 2 "$lambert" formfactor cornell --max-edge 150 --keep-partial -o "$dir/kp.mtx" 2>"$dir/err" && fail "--keep-partial ran under mpirun"
[ "$(grep -c -- "--keep-partial: error: not under mpirun (Open MPI's mpirun kills every rank" "$dir/err")" = 1 ] || fail "--keep-partial refusal: $(cat "$dir/err")"
[ ! -e "$dir/kp.mtx" ] || fail "a refused --keep-partial wrote"
# SIGINT and SIGTERM to mpirun: every rank stops, nothing is written.
for sig in INT TERM; do
  "${mpi[@]}" -np 2 "$lambert" formfactor furnace_box --max-edge 0.05 --samples 1024 -o "$dir/big.mtx" -q 2>"$dir/err" &
  pid=$!
  sleep "${DELAY:-1.5}"
  kill -$sig $pid
  start=$(date +%s%N)
  wait $pid && fail "SIG$sig: mpirun exited 0"
  elapsed=$(( ($(date +%s%N) - start) / 1000000 ))
  [ $elapsed -lt 3000 ] || fail "SIG$sig: the ranks took $elapsed ms to stop"
  ls "$dir" | grep -q "big" && fail "SIG$sig left $(ls "$dir" | grep big)"
done
echo "ok mpi"
