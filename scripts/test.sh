#!/usr/bin/env bash
# The README's second command (and CI's): install what is missing, then
#   1. build (release) and run the whole test suite;
#   2. build again with AddressSanitizer and UndefinedBehaviorSanitizer (debug, -O1, with
#      floating-point traps in the tests) and run the suite there too;
#   3. a fuzz smoke run: every parser's libFuzzer target for a few seconds (scripts/fuzz.sh).
# Any failure fails the whole. LAMBERT_QUICK=1 stops after step 1.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)")
[ "${LAMBERT_QUICK:-0}" = 1 ] && exit 0

echo "== sanitizers: ASan + UBSan =="
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Debug -DLAMBERT_SANITIZE=ON -DLAMBERT_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" > build-sanitize.log 2>&1 || { cat build-sanitize.log; exit 1; }
cmake --build build-sanitize -j"$(nproc)" >> build-sanitize.log 2>&1 || { grep -E "error" build-sanitize.log | head -40; exit 1; }
# Four tests are left out here: the pairs/rays convergence study (16× the samples on six scenes)
# takes 6.5 minutes under ASan, and the comparison at 10^5 patches would take longer; their code
# runs in the other form-factor and compare tests. The stochastic solvers' two statistical
# studies (the furnace over 40 seeds, the dense solves at two ray counts) would take minutes
# each; both solvers run here in the thread-count test and the CLI tests. The path tracer's
# calibration studies (16-32 seeds of every integrator on three scenes) would take minutes too;
# the same integrators run here in the other path tracer tests.
# The interruption test's one-second limit is for the release build; here the code runs 5-20× slower.
# So does the setup before the first row (meshing, the patch BVH and shells): the signal waits
# longer too (DELAY), or --keep-partial can be stopped before it has a row to keep.
(cd build-sanitize && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 LAMBERT_STOP_MS=4000 DELAY=4 \
  ctest --output-on-failure -j"$(nproc)" -E "pairs and rays are within 5|compare at 1e5 patches|stochastic: furnace box|stochastic: against the dense|calibration: over seeds|calibration: z-scores")

# The smoke run's mutations start from a fixed seed, so that a run on a given corpus explores the
# same inputs each time (how far it gets still depends on the machine's speed); scripts/fuzz.sh
# by hand draws a new seed each run.
echo "== fuzz smoke =="
LAMBERT_FUZZ_SEED=${LAMBERT_FUZZ_SEED:-1} scripts/fuzz.sh "${LAMBERT_FUZZ_SECONDS:-15}"
