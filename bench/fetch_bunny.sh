#!/usr/bin/env bash
# Writes the Stanford bunny (the npm package `bunny`, public domain: 1,839 vertices, 3,674
# triangles) as an OBJ for bench_hierarchical --bunny. Usage: bench/fetch_bunny.sh [OUT.obj]
# (default build/bunny.obj). Needs npm and node; downloads nothing else.
set -euo pipefail
out="${1:-$(dirname "$0")/../build/bunny.obj}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm pack --silent bunny@1.0.1 > /dev/null && tar xzf bunny-1.0.1.tgz)
node -e '
const b = require(process.argv[1]);
const lines = ["# Stanford bunny (npm package bunny 1.0.1; Stanford 3D Scanning Repository)"];
for (const p of b.positions) lines.push("v " + p.join(" "));
for (const c of b.cells) lines.push("f " + c.map(i => i + 1).join(" "));
process.stdout.write(lines.join("\n") + "\n");
' "$tmp/package" > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
