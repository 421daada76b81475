#!/usr/bin/env bash
# End-to-end checks of `lambert formfactor` through the executable: outputs, formats, the
# surface CSVs, --debug-pair, determinism across thread counts, and errors.
set -u
lambert=$1
data=$(cd "$(dirname "$0")/../data" && pwd)  # tests/data
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# Surface matrix of the parallel squares: CSV with names, areas beside it, stderr beside it.
out=$("$lambert" formfactor parallel_squares --max-edge 0.5 --surfaces --stderr "$dir/E.csv" -o "$dir/F.csv" 2>&1) || fail "surfaces run: $out"
echo "$out" | grep -q "wrote $dir/F.csv, $dir/F_areas.csv and $dir/E.csv" || fail "the wrote line names the three files: $out"
[ "$(head -1 "$dir/F.csv")" = "surface,bottom,top,sky" ] || fail "header: $(head -1 "$dir/F.csv")"
awk -F, 'NR == 2 { d = $3 - 0.199824896; if (d < -1e-6 || d > 1e-6) exit 1 }' "$dir/F.csv" || fail "F(bottom, top) = $(sed -n 2p "$dir/F.csv")"
[ "$(cat "$dir/F_areas.csv")" = $'surface,area\nbottom,1\ntop,1' ] || fail "areas: $(cat "$dir/F_areas.csv")"
[ "$(head -1 "$dir/E.csv")" = "surface,bottom,top,sky" ] || fail "E.csv (--stderr names it): $(head -1 "$dir/E.csv" 2>&1)"
[ ! -e "$dir/F_stderr.csv" ] || fail "F_stderr.csv written beside -o where --stderr named E.csv"

# Without --max-edge the faces are the patches, and no warning asks for an emitter that form
# factors do not need; `mesh` meshes the same way. A face split at a T-junction (a corner of
# the wall on the floor's edge) is said to be split.
out=$("$lambert" formfactor parallel_squares -o "$dir/P.mtx" 2>&1) || fail "faces run: $out"
echo "$out" | grep -q "2 patches" || fail "parallel squares without --max-edge: $out"
echo "$out" | grep -qi "warning" && fail "a warning where form factors need no emitter: $out"
"$lambert" mesh parallel_squares -o "$dir/P.ply" --csv "$dir/P.csv" -q || fail "mesh without --max-edge"
[ "$(wc -l < "$dir/P.csv")" -eq 3 ] || fail "mesh without --max-edge: $(cat "$dir/P.csv")"
# A model of many surfaces: mesh lists the first 40 and counts the rest (not 10^5 lines).
python3 -c "
import json, sys
json.dump({'surfaces': [{'name': f's{i}', 'material': {'rho': 0.5}, 'type': 'rectangle', 'corner': [2.0 * i, 0, 0],
                         'edge1': [1, 0, 0], 'edge2': [0, 1, 0]} for i in range(100)]}, open(sys.argv[1], 'w'))" "$dir/many.json"
out=$("$lambert" mesh "$dir/many.json" -o "$dir/many.ply" 2>&1) || fail "mesh of 100 surfaces: $out"
[[ $(echo "$out" | grep -vc warning) -eq 42 && $out == *"  ... and 60 more surfaces"* ]] || fail "mesh's surface list: $out"
cat > "$dir/t.json" <<'JSON'
{ "surfaces": [
  { "name": "floor", "material": { "rho": 0.5, "E": 1 }, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0] },
  { "name": "wall", "material": { "rho": 0.5 }, "type": "rectangle", "corner": [0.5, 0, 0], "edge1": [0, 0, 1], "edge2": [0.5, 0, 0] } ] }
JSON
out=$("$lambert" formfactor "$dir/t.json" -o "$dir/T.mtx" --csv "$dir/T.csv" 2>&1) || fail "T-junction run: $out"
echo "$out" | grep -q "2 faces meshed as [0-9]* patches: faces were split where a corner of another face lies on their edge" ||
    fail "the split faces are not said: $out"

# A non-convex quadrilateral (a dart; View3D refuses these) is meshed as its triangles: its
# surface matrix is the same as that of the dart written as two triangles combined into one
# surface, within the two runs' error columns.
vs3_head=$'T dart\nC encl=0 list=0 eps=1.e-6\nF 3\nV 1 0 0 0\nV 2 1 0.4 0\nV 3 2 0 0\nV 4 1 1.5 0\nV 5 0 0 1\nV 6 0 1.5 1\nV 7 2 1.5 1\nV 8 2 0 1'
printf '%s\nS 1 1 2 3 4 0 0 0.9 dart\nS 2 5 6 7 8 0 0 0.9 top\nEnd of data\n' "$vs3_head" > "$dir/dart.vs3"
printf '%s\nS 1 1 2 4 0 0 0 0.9 dart\nS 2 2 3 4 0 0 1 0.9 dart_b\nS 3 5 6 7 8 0 0 0.9 top\nEnd of data\n' "$vs3_head" > "$dir/dart2.vs3"
"$lambert" formfactor "$dir/dart.vs3" --method adaptive --tolerance 1e-7 --surfaces --stderr "$dir/dE.csv" -o "$dir/d.csv" -q || fail "dart run"
"$lambert" formfactor "$dir/dart2.vs3" --method adaptive --tolerance 1e-7 --surfaces --stderr "$dir/d2E.csv" -o "$dir/d2.csv" -q || fail "two-triangle dart run"
out=$("$lambert" formfactor "$dir/dart.vs3" --surfaces -o "$dir/d0.csv" 2>&1) || fail "dart without --method: $out"
echo "$out" | grep -q "method hemisphere, tolerance" || fail "a .vs3 surface matrix without --method is not by exact visibility: $out"
python3 - "$dir" <<'PY' || fail "dart against its two triangles: $(cat "$dir/d.csv" "$dir/d2.csv")"
import csv, sys
d = sys.argv[1]
def read(name):
    rows = list(csv.reader(open(f"{d}/{name}")))
    return {(r[0], h): float(v) for r in rows[1:] for h, v in zip(rows[0][1:], r[1:])}
a, ea, b, eb = read("d.csv"), read("dE.csv"), read("d2.csv"), read("d2E.csv")
assert set(a) == set(b), (sorted(a), sorted(b))
assert a[("dart", "top")] > 0.1
for k in a:
    assert abs(a[k] - b[k]) <= ea[k] + eb[k] + 1e-12, (k, a[k], b[k], ea[k], eb[k])
PY

# View3D's format 3a (shape records R, Q, T by origin, azimuth and tilt): Pinney & Bean's
# L-shaped room written both ways (tests/data/l_room_f3*.vs3) gives the same surface matrix within
# the error columns, and the room is closed: every row sums to 1 within its errors.
for f in l3 l3a; do
  "$lambert" formfactor "$data/l_room_f${f#l}.vs3" --method adaptive --tolerance 1e-6 --surfaces --stderr "$dir/${f}E.csv" -o "$dir/$f.csv" -q ||
      fail "L room run ($f)"
done
python3 - "$dir" <<'PY' || fail "the L room in formats 3 and 3a: $(cat "$dir/l3.csv" "$dir/l3a.csv")"
import csv, sys
d = sys.argv[1]
def read(name):
    rows = list(csv.reader(open(f"{d}/{name}")))
    return {(r[0], h): float(v) for r in rows[1:] for h, v in zip(rows[0][1:], r[1:])}
a, ea, b, eb = read("l3.csv"), read("l3E.csv"), read("l3a.csv"), read("l3aE.csv")
assert set(a) == set(b) and len({k[0] for k in a}) == 8, (sorted(a), sorted(b))
for k in a:
    assert abs(a[k] - b[k]) <= ea[k] + eb[k] + 1e-12, (k, a[k], b[k], ea[k], eb[k])
for m, e in ((a, ea), (b, eb)):
    for row in {k[0] for k in m}:
        s = sum(v for k, v in m.items() if k[0] == row and k[1] != "sky")
        err = sum(v for k, v in e.items() if k[0] == row and k[1] != "sky")
        assert abs(s - 1) <= err + 1e-12, (row, s, err)
PY

# A floor face under a table leg (the leg a closed box whose bottom face lies on it, back to
# back: a contact, no duplicate warning) sees nothing, though the leg's top meets the table's
# underside in its plane: its row is empty, by `hemisphere` and by `adaptive` (whose pairs leave
# out the part of the outer patch under a foot).
python3 - "$dir/leg.json" <<'PY'
import json, sys
xs = [0, 0.8, 1.0, 2]
verts, faces = [], []
def vid(p):
    if p not in verts: verts.append(p)
    return verts.index(p)
for i in range(3):
    for j in range(3):
        faces.append([vid((xs[i], xs[j], 0)), vid((xs[i + 1], xs[j], 0)), vid((xs[i + 1], xs[j + 1], 0)), vid((xs[i], xs[j + 1], 0))])
json.dump({"materials": {"w": {"rho": 0.5, "E": 1}, "g": {"rho": 0.4}}, "surfaces": [
    {"name": "room", "material": "w", "type": "box", "min": [0, 0, 0], "max": [2, 2, 1], "normals": "inward", "omit": ["-z"]},
    {"name": "floor", "material": "w", "type": "mesh", "vertices": [list(v) for v in verts], "faces": faces},
    {"name": "leg", "material": "g", "type": "box", "min": [0.8, 0.8, 0], "max": [1.0, 1.0, 0.7]},
    {"name": "top", "material": "g", "type": "box", "min": [0.5, 0.5, 0.7], "max": [1.5, 1.5, 0.75]}]}, open(sys.argv[1], "w"))
PY
for method in hemisphere adaptive; do
  out=$("$lambert" formfactor "$dir/leg.json" --method $method -o "$dir/leg.mtx" --csv "$dir/leg.csv" 2>&1) || fail "leg run: $out"
  echo "$out" | grep -q coincide && fail "a foot on the floor warned of as a duplicate: $out"
  under=$(awk -F, '$2 == "floor" && $4 > 0.8 && $4 < 1 && $5 > 0.8 && $5 < 1 { print $1 + 1 }' "$dir/leg.csv")
  [ -n "$under" ] || fail "no floor face under the leg in $(cat "$dir/leg.csv")"
  awk -v i="$under" '$1 == i && $0 !~ /^%/' "$dir/leg.mtx" | grep -q . && fail "$method: the face under the leg sees $(awk -v i="$under" '$1 == i' "$dir/leg.mtx")"
done
# Two panels back to back are no foot of each other: A's front sees C above it (C-11, 0.199825).
cat > "$dir/b2b.json" <<'JSON'
{"name": "b2b", "materials": {"m": {"rho": 0.5}}, "surfaces": [
  {"name": "A", "material": "m", "type": "rectangle", "corner": [0,0,0], "edge1": [1,0,0], "edge2": [0,1,0]},
  {"name": "B", "material": "m", "type": "rectangle", "corner": [0,0,0], "edge1": [0,1,0], "edge2": [1,0,0]},
  {"name": "C", "material": "m", "type": "rectangle", "corner": [0,0,1], "edge1": [0,1,0], "edge2": [1,0,0]}]}
JSON
for method in adaptive hemisphere; do
  "$lambert" formfactor "$dir/b2b.json" --method $method --surfaces -o "$dir/b2b.csv" -q || fail "b2b run ($method)"
  awk -F, '$1 == "A" { if ($4 < 0.1998 || $4 > 0.1999) exit 1 }' "$dir/b2b.csv" || fail "$method: back-to-back panels: $(cat "$dir/b2b.csv")"
done

# The sky column: a unit cube open at the top. The floor's sky is its factor to the opening,
# the parallel unit squares' closed form 0.199824896; by reciprocity the walls' is
# (1 − 0.199824896) / 4. Each within its own error column.
cat > "$dir/open.json" <<'JSON'
{ "surfaces": [
  { "name": "floor", "material": { "rho": 0.5, "E": 1 }, "type": "rectangle", "corner": [0, 0, 0], "edge1": [1, 0, 0], "edge2": [0, 1, 0] },
  { "name": "walls", "material": { "rho": 0.5 }, "type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "normals": "inward", "omit": ["-z", "+z"] } ] }
JSON
"$lambert" formfactor "$dir/open.json" --max-edge 0.25 --method hemisphere --tolerance 1e-6 --surfaces --stderr "$dir/openE.csv" -o "$dir/open.csv" \
  --csv "$dir/openP.csv" -q ||
  fail "open box run"
python3 - "$dir" <<'PY' || fail "sky column: $(cat "$dir/open.csv" "$dir/openE.csv")"
import csv, sys
d = sys.argv[1]
F = {r[0]: dict(zip(csv.reader(open(f"{d}/open.csv")).__next__()[1:], map(float, r[1:]))) for r in list(csv.reader(open(f"{d}/open.csv")))[1:]}
E = {r[0]: dict(zip(csv.reader(open(f"{d}/openE.csv")).__next__()[1:], map(float, r[1:]))) for r in list(csv.reader(open(f"{d}/openE.csv")))[1:]}
exact = {"floor": 0.199824896, "walls": (1 - 0.199824896) / 4}
for s, v in exact.items():
    assert abs(F[s]["sky"] - v) <= E[s]["sky"] + 1e-9, (s, F[s]["sky"], v, E[s]["sky"])
    assert E[s]["sky"] < 1e-3, (s, E[s]["sky"])
# Per patch (--csv): the floor's patches' skies, area-weighted, are the floor's, within their errors.
rows = list(csv.DictReader(open(f"{d}/openP.csv")))
floor = [r for r in rows if r["surface"] == "floor"]
area = sum(float(r["area"]) for r in floor)
sky = sum(float(r["area"]) * float(r["sky"]) for r in floor) / area
error = sum(float(r["area"]) * float(r["sky_error"]) for r in floor) / area
assert len(floor) == 16 and abs(sky - exact["floor"]) <= error + 1e-9, (len(floor), sky, error)
PY

# A surface that encloses all the rest (the sphere's inside) takes its entries from the other
# surfaces' rows and its own from closure: none of its rows is computed, and F = 1 exactly.
out=$("$lambert" formfactor sphere_interior --surfaces --stderr "$dir/SE.csv" -o "$dir/S.csv" 2>&1) || fail "sphere run: $out"
echo "$out" | grep -q "sphere encloses the rest: its 1152 patches' rows were not computed" || fail "enclosure message: $out"
[ "$(cat "$dir/S.csv")" = $'surface,sphere,sky\nsphere,1,0' ] || fail "sphere F: $(cat "$dir/S.csv")"
"$lambert" formfactor sphere_interior --surfaces --every-row --method rays --samples 64 -o "$dir/S2.csv" -q || fail "sphere --every-row"
[ "$(head -1 "$dir/S2.csv")" = "surface,sphere,sky" ] && awk -F, 'NR == 2 { if ($2 - 1 > 1e-12 || 1 - $2 > 1e-12 || $3 > 1e-12 || $3 < -1e-12) exit 1 }' "$dir/S2.csv" ||
  fail "sphere F with every row (rays: every ray hits; the sky 0 up to the rows' rounding): $(cat "$dir/S2.csv")"
err=$("$lambert" formfactor sphere_interior --every-row -o "$dir/S3.mtx" 2>&1 >/dev/null) && fail "--every-row without --surfaces accepted"
[[ $err == *"--every-row requires --surfaces"* ]] || fail "message: $err"
[ ! -e "$dir/S3.mtx" ] || fail "wrote S3.mtx"

# Patch matrix in Matrix Market, with standard errors and the patch table; same bits for 1 and 2 threads.
for t in 1 2; do
  "$lambert" formfactor cornell --max-edge 120 --method pairs --samples 64 --threads $t -o "$dir/F$t.mtx" --stderr "$dir/E$t.mtx" \
    --csv "$dir/p.csv" -q || fail "cornell run with $t threads"
done
cmp -s "$dir/F1.mtx" "$dir/F2.mtx" || fail "F differs between 1 and 2 threads"
cmp -s "$dir/E1.mtx" "$dir/E2.mtx" || fail "E differs between 1 and 2 threads"
head -1 "$dir/F1.mtx" | grep -q "^%%MatrixMarket matrix coordinate real general$" || fail "banner"
n=$(($(wc -l < "$dir/p.csv") - 1))
grep -v '^%' "$dir/F1.mtx" | head -1 | grep -q "^$n $n " || fail "size line does not match the $n patches"

# --debug-pair prints the entry the matrix holds.
entry=$(awk '!/^%/ && NF == 3 && ++k == 2 { print $1, $2, $3 }' "$dir/F1.mtx")
read -r i j value <<< "$entry"
out=$("$lambert" formfactor cornell --max-edge 120 --method pairs --samples 64 --debug-pair $((i - 1)),$((j - 1)))
echo "$out" | grep -q "F_ij = " || fail "debug output: $out"
printf '%s\n' "$out" | awk -v v="$value" '/F_ij = / { split($3, a, " "); d = a[1] - v; if (d < -1e-9 * v || d > 1e-9 * v) exit 1 }' \
  || fail "debug-pair value differs from the matrix entry $value: $out"

# adaptive: exact visibility; the quadrant obstruction hides exactly 1/4 (0.149868672); no
# random numbers, so 1 and 2 threads and any seed give the same bytes; --debug-pair says how.
"$lambert" formfactor obstructed_squares --max-edge 0.5 --method adaptive --tolerance 1e-6 --surfaces -o "$dir/A.csv" -q || fail "adaptive run"
awk -F, 'NR == 2 { d = $3 - 0.149868672; if (d < -1e-7 || d > 1e-7) exit 1 }' "$dir/A.csv" || fail "adaptive F(bottom, top) = $(sed -n 2p "$dir/A.csv")"
for t in 1 2; do
  "$lambert" formfactor cornell --max-edge 150 --method adaptive --tolerance 1e-3 --threads $t --seed $t -o "$dir/A$t.mtx" -q || fail "adaptive $t threads"
done
# (the header names the seed; the entries must not depend on it)
cmp -s <(grep -v '^%' "$dir/A1.mtx") <(grep -v '^%' "$dir/A2.mtx") || fail "adaptive F differs between 1 and 2 threads, seeds 1 and 2"
out=$("$lambert" formfactor obstructed_squares --max-edge 0.5 --method adaptive --debug-pair 0,4)
echo "$out" | grep -q "patches reaching into the shaft: [1-9]" || fail "adaptive debug output: $out"
# hemisphere: --debug-pair says how the entry was computed (the views, or the contour formula alone).
out=$("$lambert" formfactor obstructed_squares --max-edge 0.5 --method hemisphere --debug-pair 0,5)
echo "$out" | grep -q "this entry: in the views" || fail "hemisphere debug output (obstructed): $out"
out=$("$lambert" formfactor parallel_squares --max-edge 0.25 --method hemisphere --debug-pair 0,16)
echo "$out" | grep -q "this entry: clear" || fail "hemisphere debug output (clear): $out"

# Errors: one line naming the place, non-zero exit, nothing written.
err=$("$lambert" formfactor parallel_squares --debug-pair 1,x 2>&1 >/dev/null) && fail "bad --debug-pair accepted"
[[ $err == "--debug-pair: error: expected two patch ids"* ]] || fail "message: $err"
err=$("$lambert" formfactor parallel_squares -o "$dir/missing/F.mtx" 2>&1 >/dev/null) && fail "missing output directory accepted"
[[ $err == *"error: output directory"* ]] || fail "message: $err"
[ ! -e "$dir/missing" ] || fail "created the missing directory"
err=$("$lambert" formfactor cornell --patches 200 --storage dense --max-memory 0.0001 -o "$dir/G.mtx" 2>&1 >/dev/null) && fail "memory guard"
[[ $err == *"--storage sparse"* ]] || fail "memory message: $err"
[ ! -e "$dir/G.mtx" ] || fail "partial output after the memory error"
# Numbers that are not numbers: NaN and infinities are refused, and the message says what was
# expected (not the range of a double).
for flag in "--max-edge nan" "--max-edge inf" "--tolerance nan --method adaptive" "--samples -5" "--threads -1" "--seed -1"; do
  # shellcheck disable=SC2086
  err=$("$lambert" formfactor parallel_squares $flag -o "$dir/N.mtx" 2>&1 >/dev/null) && fail "$flag accepted"
  [[ $err == "--"*": error: '"*"' is not a "* && $(echo "$err" | wc -l) -eq 1 ]] || fail "message for $flag: $err"
  [[ $err == *"1797693134862315"* ]] && fail "message for $flag prints a double's range: $err"
  [ ! -e "$dir/N.mtx" ] || fail "output after $flag"
done
# Scenes at the edges of double's range, and far from the origin: opposed unit squares scaled by
# 1e-60 and 1e60 and moved 1e9 out give F = 0.199825 (Howell C-11) within the estimates, by
# exact visibility and by rays (Embree's single precision sees the scene centred and scaled to a
# unit diagonal: before, F was 0 from 1e19 on and at 1e-20); beyond 1e75 and below 1e-75 the
# squares of areas leave the range, which is an error naming the face.
for place in "1e-60 0" "1e60 0" "1 1e9"; do
  read -r scale offset <<< "$place"
  python3 - "$scale" "$offset" "$dir/far.json" <<'PY'
import json, sys
s, o = float(sys.argv[1]), float(sys.argv[2])
json.dump({"surfaces": [
    {"name": "a", "material": {"rho": 0.5, "E": 1e-150 if s > 1 else 1}, "type": "rectangle", "corner": [o, o, 0], "edge1": [s, 0, 0], "edge2": [0, s, 0]},
    {"name": "b", "material": {"rho": 0.5}, "type": "rectangle", "corner": [o, o, s], "edge1": [0, s, 0], "edge2": [s, 0, 0]}]}, open(sys.argv[3], "w"))
PY
  for method in hemisphere rays; do
    "$lambert" formfactor "$dir/far.json" --method $method --surfaces --stderr "$dir/farE.csv" -o "$dir/far.csv" -q || fail "$method at $place"
    python3 - "$dir" "$method" <<'PY' || fail "$method, scale and offset $place: $(cat "$dir/far.csv" "$dir/farE.csv")"
import csv, sys
d, method = sys.argv[1], sys.argv[2]
F = float(list(csv.DictReader(open(f"{d}/far.csv")))[0]["b"])
E = float(list(csv.DictReader(open(f"{d}/farE.csv")))[0]["b"])
k = 1 if method == "hemisphere" else 5  # an error bound; a standard error
assert abs(F - 0.199824896) <= k * E + 1e-9, (F, E)
PY
  done
done
for size in 1e-100 1e100; do
  sed -e "s/\"edge1\": \[[^]]*\]/\"edge1\": [$size, 0, 0]/" -e "s/\"edge2\": \[[^]]*\]/\"edge2\": [0, $size, 0]/" "$dir/far.json" > "$dir/bad_far.json"
  err=$("$lambert" formfactor "$dir/bad_far.json" -o "$dir/bf.mtx" 2>&1) && fail "a face $size across accepted"
  [[ $err == *"/surfaces/0: error: face "*"1e-75"* || $err == *"/surfaces/0: error: face vertex "*"expected coordinates below 1e75"* ]] || fail "size $size: $err"
done
sed 's/1000000000.0/10000000.0/g' "$dir/far.json" > "$dir/near.json"
err=$("$lambert" formfactor "$dir/near.json" --surfaces -o "$dir/far.csv" -q 2>&1)
[[ $err != *"warning"* ]] || fail "a warning 1e7 out (6e6 times its size): $err"
sed 's/1000000000.0/1000000000000.0/g' "$dir/far.json" > "$dir/farther.json"
err=$("$lambert" formfactor "$dir/farther.json" --surfaces -o "$dir/far.csv" -q 2>&1) || fail "1e12 out: $err"
[[ $err == *"warning: the scene lies 1e+12 from the origin"*"keep about 4 of their 16 digits"* ]] || fail "no warning 1e12 out: $err"

# A flag that is not one, and a film filter reaching a million pixels a sample: one line, exit 1.
err=$("$lambert" formfactor parallel_squares --bogus -o "$dir/N.mtx" 2>&1 >/dev/null); status=$?
[[ $status -eq 1 && $err == "lambert: error: The following argument was not expected: --bogus"* && $(echo "$err" | wc -l) -eq 1 ]] ||
  fail "unknown flag: status $status, $err"
err=$("$lambert" nosuch 2>&1 >/dev/null); status=$?
[[ $status -eq 1 && $err == "lambert: error: unknown command 'nosuch' (expected one of scenes, mesh, formfactor,"* ]] || fail "unknown command: status $status, $err"
err=$("$lambert" pathtrace cornell --filter-radius 1e9 -o "$dir/N.exr" 2>&1 >/dev/null); status=$?
[[ $status -eq 1 && $err == "--filter-radius: error: '1e9' is not a finite number in (0, 64] pixels"* ]] || fail "--filter-radius 1e9: status $status, $err"
# More threads than cores: the cores, said once (not TBB's own warning), and the same bytes.
err=$("$lambert" formfactor parallel_squares --threads 100000 -o "$dir/T1.mtx" -q 2>&1) || fail "--threads 100000: $err"
[[ $err == "warning: --threads 100000: this machine runs "*" at once; using "* && $err != *TBB* ]] || fail "--threads 100000: $err"
"$lambert" formfactor parallel_squares --threads 1 -o "$dir/T2.mtx" -q || fail "--threads 1"
cmp -s "$dir/T1.mtx" "$dir/T2.mtx" || fail "--threads 100000 changed the matrix"
# Progress where stderr is not a terminal (a log file): whole lines, no carriage returns.
"$lambert" formfactor cornell --max-edge 100 --method rays --samples 40000 -o "$dir/R.mtx" 2> "$dir/log.txt" || fail "progress run"
grep -q $'\r' "$dir/log.txt" && fail "carriage returns in a log: $(od -c "$dir/log.txt" | head)"
grep -q "^form factors (rays.*100% " "$dir/log.txt" || fail "no final progress line in the log of a run over a second: $(cat "$dir/log.txt")"
echo "ok formfactor cli"
