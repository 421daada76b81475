#!/usr/bin/env bash
# check.sh LAMBERT DIR FILE: runs `lambert mesh DIR/FILE` (a .mtx file: `lambert radiosity
# parallel_squares --ff DIR/FILE`) and checks it against FILE's line in
# DIR/expected.txt (tab-separated: file, kind, where, message):
#   error:   exit status ≠ 0; stderr is exactly one line "DIR/<where>...: error: ...<message>...";
#            nothing is left in the output directory.
#   warning: exit status 0; stderr has a line with "warning:" and <message>; the output exists.
set -u
lambert=$1 dir=$2 file=$3
IFS=$'\t' read -r _ kind where message < <(awk -F'\t' -v f="$file" '$1 == f' "$dir/expected.txt")
out=$(mktemp -d)
err=$(mktemp)
trap 'rm -rf "$out" "$err"' EXIT
if [[ $file == *.mtx ]]; then
  "$lambert" radiosity parallel_squares --ff "$dir/$file" -o "$out/radiosity" -q 2>"$err" >/dev/null
  status=$?
  rmdir "$out/radiosity" 2>/dev/null  # created before the matrix is read; empty on an error
else
  "$lambert" mesh "$dir/$file" --max-edge 1 -o "$out/patches.ply" --csv "$out/patches.csv" 2>"$err" >/dev/null
  status=$?
fi
fail() { echo "FAIL $file: $*"; echo "--- stderr:"; cat "$err"; exit 1; }
case $kind in
  error)
    [ $status -ne 0 ] || fail "exit status 0, expected an error"
    [ "$(wc -l < "$err")" -eq 1 ] || fail "expected exactly one line on stderr"
    line=$(cat "$err")
    [[ $line == "$dir/$where"*": error: "* ]] || fail "expected the line to start with '$dir/$where' and say ': error: '"
    [[ $line == *"$message"* ]] || fail "expected the message to contain '$message'"
    [ -z "$(ls -A "$out")" ] || fail "output left behind: $(ls -A "$out")"
    ;;
  warning)
    [ $status -eq 0 ] || fail "exit status $status, expected success with a warning"
    grep -q "warning:.*$message" "$err" || fail "expected a warning containing '$message'"
    [ -s "$out/patches.ply" ] || fail "expected the output to be written"
    ;;
  *) echo "FAIL $file: no line for it in expected.txt"; exit 1 ;;
esac
echo "ok $file: $(head -1 "$err")"
