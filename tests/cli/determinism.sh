#!/usr/bin/env bash
# Same seed, same bytes, whatever the thread count: formfactor, radiosity (dense, hierarchical and both stochastic solvers), pathtrace (with
# per-patch estimates) and compare (report included) run with --threads 1 and 2 write
# identical files, all but the timings.
set -u
lambert=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

for t in 1 2; do
  mkdir -p "$dir/$t/pt"
  "$lambert" formfactor cornell --max-edge 150 --samples 8 --seed 5 --threads $t -o "$dir/$t/F.mtx" --csv "$dir/$t/patches.csv" \
    --stderr "$dir/$t/E.mtx" -q || fail "formfactor, $t threads"
  "$lambert" radiosity cornell --max-edge 150 --method rays --samples 512 --seed 5 --spp 4 --threads $t -o "$dir/$t/rad" -q \
    || fail "radiosity, $t threads"
  "$lambert" radiosity cornell --solver hierarchical --epsilon 1e-2 --shading smooth --seed 5 --spp 4 --threads $t -o "$dir/$t/hier" -q \
    || fail "radiosity --solver hierarchical, $t threads"
  "$lambert" radiosity cornell --solver stochastic-jacobi --max-edge 150 --rays 400000 --seed 5 --spp 4 --threads $t -o "$dir/$t/sj" -q \
    || fail "radiosity --solver stochastic-jacobi, $t threads"
  "$lambert" radiosity furnace_box --solver random-walk --max-edge 0.5 --rays 200000 --seed 5 --spp 4 --threads $t -o "$dir/$t/rw" -q \
    || fail "radiosity --solver random-walk, $t threads"
  "$lambert" pathtrace cornell --integrator bdpt --spp 8 --batches 4 --resolution 48 48 --patch-estimates --max-edge 150 \
    --patch-samples 16 --seed 5 --threads $t -o "$dir/$t/pt/image.exr" -q || fail "pathtrace, $t threads"
  "$lambert" compare furnace_box --max-edge 0.5 --method rays --samples 256 --resolution 32 32 --spp 16 --batches 4 --levels 2 \
    --steps 3 --patch-samples 32 --seed 5 --threads $t -o "$dir/$t/cmp" -q || fail "compare, $t threads"
done
count=0
while IFS= read -r f; do
  case "$f" in *timings.json) continue ;; esac
  cmp -s "$dir/1/$f" "$dir/2/$f" || fail "$f differs between 1 and 2 threads"
  count=$((count + 1))
done < <(cd "$dir/1" && find . -type f | sort)
[ "$count" -ge 20 ] || fail "only $count files compared"
echo "ok determinism: $count files identical for 1 and 2 threads"
