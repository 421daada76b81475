#!/usr/bin/env bash
# examples/minimal.cpp against the lambert executable: on the Cornell box at 100 mm, the
# example's per-surface mean radiosity must be the area-weighted mean of `lambert radiosity`'s
# patches.csv (same scene, mesh, method and seed: the same solution), its residual below the
# solver's tolerance and its energy balance closed; a scene that does not exist must give the
# one-line error and exit status 1.
# Usage: minimal.sh MINIMAL LAMBERT
set -euo pipefail
minimal=$1 lambert=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$minimal" cornell 100 > "$work/example.txt"
"$lambert" radiosity cornell --max-edge 100 --solver direct -q -o "$work/cli"
/usr/bin/python3 - "$work/example.txt" "$work/cli/patches.csv" <<'PY'
import csv, re, sys
text = open(sys.argv[1]).read()
print(text, end="")
residual = float(re.search(r"relative residual (\S+)", text).group(1))
assert residual < 1e-6, f"residual {residual}"
example = {m[0]: tuple(map(float, m[1:])) for m in re.findall(r"^\s+(\S+)\s+B = \((\S+), (\S+), (\S+)\)", text, re.M)}
sums = {}
for row in csv.DictReader(open(sys.argv[2])):
    a = float(row["area"])
    s = sums.setdefault(row["surface"], [0.0, 0.0, 0.0, 0.0])
    s[0] += a
    for c, k in enumerate(("B_r", "B_g", "B_b")):
        s[c + 1] += a * float(row[k])
assert set(example) == set(sums), f"surfaces {sorted(example)} against {sorted(sums)}"
for name, (area, *B) in sums.items():
    for c in range(3):
        want, got = B[c] / area, example[name][c]
        assert abs(got - want) <= 1e-3 * abs(want) + 1e-12, f"{name} channel {c}: example {got}, lambert {want}"
emitted, absorbed, escaped = map(float, re.search(r"emitted (\S+) W, absorbed (\S+) W, escaped (\S+) W", text).groups())
assert abs(emitted - absorbed - escaped) <= 1e-3 * emitted, f"balance {emitted} {absorbed} {escaped}"
print(f"ok: {len(sums)} surfaces agree with lambert radiosity to 1e-3")
PY

set +e
"$minimal" no_such_scene > "$work/out.txt" 2> "$work/err.txt"
status=$?
set -e
[ "$status" -eq 1 ] || { echo "exit status $status for a missing scene (expected 1)"; exit 1; }
grep -q "error:" "$work/err.txt" || { echo "no error line:"; cat "$work/err.txt"; exit 1; }
[ "$(wc -l < "$work/err.txt")" -eq 1 ] || { echo "more than one line:"; cat "$work/err.txt"; exit 1; }
echo "ok: $(cat "$work/err.txt")"
