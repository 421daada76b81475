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
    run "$scene.surfaces" formfactor "$scene" --max-edge $h --method hemisphere --surfaces --stderr E.csv -o F.csv
    case "$scene" in
    cornell | furnace_box)  # the scenes with an emitter
        for solver in direct hierarchical stochastic-jacobi; do
            run "$scene.$solver" radiosity "$scene" --max-edge $h --solver $solver -o out
        done ;;
    esac
done
for method in hybrid adaptive hemisphere; do
    run "room.vs3.$method" formfactor "$root/examples/room.vs3" --method $method --surfaces --stderr E.csv -o F.csv
done
# A cluttered room (what the built-in scenes lack): boxes resting on the floor and against a
# wall, a table on four legs, a floating box, a lamp. Solids, faces and contacts for hemisphere.
cat > "$work/office.json" <<'JSON'
{ "name": "office", "materials": { "white": { "rho": 0.7 }, "grey": { "rho": 0.4 }, "lamp": { "rho": 0.5, "E": 10 } },
  "surfaces": [
    { "name": "room", "material": "white", "type": "box", "min": [0, 0, 0], "max": [4, 3, 2.5], "normals": "inward" },
    { "name": "cabinet", "material": "grey", "type": "box", "min": [3.2, 2.4, 0], "max": [4, 3, 1.2], "omit": ["-z", "+x", "+y"] },
    { "name": "desk_top", "material": "grey", "type": "box", "min": [1, 1, 0.7], "max": [2.6, 1.8, 0.75] },
    { "name": "leg1", "material": "grey", "type": "box", "min": [1, 1, 0], "max": [1.05, 1.05, 0.7], "omit": ["-z", "+z"] },
    { "name": "leg2", "material": "grey", "type": "box", "min": [2.55, 1, 0], "max": [2.6, 1.05, 0.7], "omit": ["-z", "+z"] },
    { "name": "leg3", "material": "grey", "type": "box", "min": [1, 1.75, 0], "max": [1.05, 1.8, 0.7], "omit": ["-z", "+z"] },
    { "name": "leg4", "material": "grey", "type": "box", "min": [2.55, 1.75, 0], "max": [2.6, 1.8, 0.7], "omit": ["-z", "+z"] },
    { "name": "crate", "material": "white", "type": "box", "min": [0.3, 2.2, 0.4], "max": [0.8, 2.7, 0.9] },
    { "name": "lamp", "material": "lamp", "type": "rectangle", "corner": [1.5, 1.2, 2.49], "edge1": [0, 0.6, 0], "edge2": [1, 0, 0] }
  ] }
JSON
for method in hybrid hemisphere; do
    run "office.$method" formfactor ../office.json --max-edge 0.5 --method $method -o F.mtx --stderr E.mtx
done
run "office.surfaces" formfactor ../office.json --max-edge 0.5 --method hemisphere --surfaces --stderr E.csv -o F.csv
run "office.stochastic" radiosity ../office.json --max-edge 0.25 --solver stochastic-jacobi -o out
run "office.hierarchical" radiosity ../office.json --max-edge 0.25 --solver hierarchical -o out
# An open block (no enclosure: the sky sees what the ground and walls do not): buildings on a
# ground plane, for the views that hold only blockers and the entries with clear shafts.
cat > "$work/block.json" <<'JSON'
{ "name": "block", "materials": { "ground": { "rho": 0.3 }, "wall": { "rho": 0.5 } },
  "surfaces": [
    { "name": "ground", "material": "ground", "type": "rectangle", "corner": [0, 0, 0], "edge1": [40, 0, 0], "edge2": [0, 40, 0] },
    { "name": "a", "material": "wall", "type": "box", "min": [5, 5, 0], "max": [15, 12, 12], "omit": ["-z"] },
    { "name": "b", "material": "wall", "type": "box", "min": [22, 6, 0], "max": [30, 14, 20], "omit": ["-z"] },
    { "name": "c", "material": "wall", "type": "box", "min": [8, 20, 0], "max": [16, 34, 8], "omit": ["-z"] },
    { "name": "d", "material": "wall", "type": "box", "min": [24, 22, 0], "max": [34, 30, 16], "omit": ["-z"] }
  ] }
JSON
for method in hemisphere adaptive; do
    run "block.$method" formfactor ../block.json --max-edge 4 --method $method --tolerance 1e-5 -o F.mtx --stderr E.mtx
done
run "office.adaptive" formfactor ../office.json --max-edge 1 --method adaptive -o F.mtx --stderr E.mtx
cd "$work"
find . -type f ! -name '*timings*' ! -name office.json ! -name block.json | sort | xargs sha256sum
