#!/usr/bin/env bash
# Fuzzes every input parser with libFuzzer: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# (default 600 s each; targets scene_json obj mesh vs3 matrix_market). Builds build-fuzz/ with
# clang, ASan and UBSan; each target starts from fuzz/seeds/TARGET plus the built-in scenes and
# the bad-input corpus, keeps its growing corpus in build-fuzz/corpus/TARGET, and writes what it
# finds to fuzz/findings/TARGET/. Exits non-zero if any target found something. LAMBERT_FUZZ_SEED
# fixes libFuzzer's seed (default 0: a new one each run).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene_json obj mesh vs3 matrix_market)

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLAMBERT_FUZZ=ON -DLAMBERT_BUILD_TESTS=OFF \
  -DLAMBERT_BUILD_BENCH=OFF > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j"$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}") >> build-fuzz.log 2>&1 || { tail -40 build-fuzz.log; exit 1; }

status=0
passed=0
failed=0
for t in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$t
  findings=fuzz/findings/$t
  mkdir -p "$corpus" "$findings"
  cp -n fuzz/seeds/$t/* "$corpus"/ 2>/dev/null || true
  case $t in
    scene_json) cp -n scenes/*.json tests/bad_input/*.json "$corpus"/ ;;
    obj) cp -n tests/bad_input/*.obj "$corpus"/ ;;
    mesh) for f in tests/bad_input/*.ply; do { printf '\x00'; cat "$f"; } > "$corpus/$(basename "$f")"; done ;;
    vs3) cp -n tests/bad_input/*.vs3 "$corpus"/ ;;
  esac
  echo "fuzz_$t: ${seconds} s"
  if ! build-fuzz/fuzz/fuzz_$t "$corpus" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 -seed="${LAMBERT_FUZZ_SEED:-0}" \
       -artifact_prefix="$findings/" -print_final_stats=1 > "build-fuzz/fuzz_$t.log" 2>&1; then
    echo "fuzz_$t: FOUND SOMETHING, see $findings/ and build-fuzz/fuzz_$t.log"; grep -m3 -E "ERROR|SUMMARY|runtime error" "build-fuzz/fuzz_$t.log" || true
    status=1
    failed=$((failed + 1))
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "build-fuzz/fuzz_$t.log" | tr '\n' ' '; echo
    passed=$((passed + 1))
  fi
done
echo "fuzz: $passed passed, $failed failed"
exit $status
