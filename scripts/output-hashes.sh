#!/usr/bin/env bash
# For refactors that must not change behaviour: runs the lambert executable on every built-in
# scene and the example .vs3 (meshing, each form-factor method, the surface matrix, a radiosity
# solve by each kind of solver) and prints one line per output file, "sha256  name". Run it
# before and after the change and diff the two listings.
# Usage: scripts/output-hashes.sh [LAMBERT] > hashes.txt   (LAMBERT: build/cli/lambert)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
lambert=$(realpath "${1:-build/cli/lambert}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # run NAME ARGS...: the outputs go to $work/NAME
    local name=$1
    shift
    mkdir -p "$work/$name"
    (cd "$work/$name" && "$lambert" "$@" -q > /dev/null 2>&1) || echo "failed: $name" >&2
}
for scene in $("$lambert" scenes | awk '{print $1}'); do
    h=0.25
    [ "$scene" = cornell ] && h=100
    run "$scene.mesh" mesh "$scene" --max-edge $h -o p.ply --csv p.csv
    for method in hybrid pairs rays hemisphere; do
        run "$scene.$method" formfactor "$scene" --max-edge $h --method $method -o F.mtx --stderr E.mtx
    done
    [ "$scene" = cornell ] || run "$scene.adaptive" formfactor "$scene" --max-edge $h --method adaptive -o F.mtx --stderr E.mtx
    run "$scene.surfaces" formfactor "$scene" --max-edge $h --method hemisphere --surfaces --stderr E.mtx -o F.csv
    case "$scene" in
    cornell | furnace_box)  # the scenes with an emitter
        for solver in direct hierarchical stochastic-jacobi; do
            run "$scene.$solver" radiosity "$scene" --max-edge $h --solver $solver -o out
        done ;;
    esac
done
for method in hybrid adaptive hemisphere; do
    run "room.vs3.$method" formfactor "$root/examples/room.vs3" --method $method --surfaces --stderr E.mtx -o F.csv
done
cd "$work"
find . -type f ! -name '*timings*' | sort | xargs sha256sum
