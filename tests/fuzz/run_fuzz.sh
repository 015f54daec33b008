#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz against the installed build tree, runs the reader tests
# under ASan and UBSan (asan_reader_tests), replays the regression
# corpus (every input that ever found a defect: tests/fuzz/regressions/<harness>/), then fuzzes each
# harness for SECONDS from the committed seeds, with a fixed seed. Exit 0: no finding; 1: a finding
# (its input is printed and kept under $FLEXARM_FUZZ_ARTIFACTS or the scratch folder); 77: skipped
# (no clang with libFuzzer here).
# Usage: run_fuzz.sh BUILD_DIR SOURCE_DIR [SECONDS per harness, default 20]
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) seconds=${3:-20}
command -v clang++ >/dev/null || { echo "run_fuzz: no clang++: skipped"; exit 77; }
echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' > /tmp/flexarm-fuzz-probe.$$.cpp
if ! clang++ -fsanitize=fuzzer /tmp/flexarm-fuzz-probe.$$.cpp -o /tmp/flexarm-fuzz-probe.$$ 2>/dev/null; then
  rm -f /tmp/flexarm-fuzz-probe.$$*; echo "run_fuzz: clang++ has no libFuzzer (Debian: libclang-rt-14-dev): skipped"; exit 77
fi
rm -f /tmp/flexarm-fuzz-probe.$$*
scratch=$(mktemp -d "${TMPDIR:-/tmp}/flexarm-fuzz.XXXXXX")
keep=${FLEXARM_FUZZ_ARTIFACTS:-}
trap '[ -n "$keep" ] || rm -rf "$scratch"' EXIT
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch/install.log"
CXX=clang++ cmake -S "$src/tests/fuzz" -B "$scratch/build" -DCMAKE_BUILD_TYPE=None \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" -DFLEXARM_SOURCE_DIR="$src" > "$scratch/configure.log" || { cat "$scratch/configure.log"; exit 1; }
start=$(date +%s)
cmake --build "$scratch/build" -j2 > "$scratch/build.log" || { tail -50 "$scratch/build.log"; exit 1; }
echo "run_fuzz: harnesses built in $(( $(date +%s) - start )) s"

# Seeds per harness: the shipped inputs, the malformed files of the unit tests, and tests/fuzz/corpus.
seeds() {
  case $1 in
    problem) echo "$src/problems" "$src/tests/data/bad_problems" ;;
    tune_job) echo "$src/problems/tune" ;;
    learn_problem) echo "$src/problems/learn" ;;
    csv) echo "$src/problems/torques" ;;
  esac
  if [ -d "$src/tests/fuzz/corpus/$1" ]; then echo "$src/tests/fuzz/corpus/$1"; fi
}
status=0
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# The reader tests under the sanitizers first (the suite's ASan/UBSan subset).
if "$scratch/build/asan_reader_tests" --gtest_brief=1 > "$scratch/asan_reader_tests.log" 2>&1; then
  echo "run_fuzz: asan_reader_tests: $(grep -o '[0-9]* tests\? from [0-9]* test suites\? ran' "$scratch/asan_reader_tests.log"), passed under ASan + UBSan"
else
  echo "run_fuzz: asan_reader_tests FAILED under ASan + UBSan:"; tail -40 "$scratch/asan_reader_tests.log"; status=1
fi
for h in problem setting tune_job riccati_input learn_problem csv script_string; do
  bin="$scratch/build/fuzz_$h"
  reg="$src/tests/fuzz/regressions/$h"
  if [ -d "$reg" ] && [ -n "$(ls -A "$reg")" ]; then
    if ! "$bin" "$reg"/* > "$scratch/$h.replay.log" 2>&1; then
      echo "run_fuzz: $h: a regression input fails again:"; tail -30 "$scratch/$h.replay.log"; status=1; continue
    fi
  fi
  mkdir -p "$scratch/corpus/$h" "$scratch/artifacts/$h"
  # shellcheck disable=SC2046
  if "$bin" -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 -print_final_stats=1 \
       -artifact_prefix="$scratch/artifacts/$h/" "$scratch/corpus/$h" $(seeds $h) > "$scratch/$h.log" 2>&1; then
    echo "run_fuzz: $h: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$scratch/$h.log" | grep -o '[0-9]*$') inputs in ${seconds} s, no finding"
  else
    status=1
    echo "run_fuzz: $h: FINDING"; grep -E "ERROR|SUMMARY|property violated|terminate|what\(\)" "$scratch/$h.log" | head -10
    for f in "$scratch/artifacts/$h"/*; do
      [ -f "$f" ] || continue
      echo "  input $f (base64; add it to tests/fuzz/regressions/$h/ with the fix):"; base64 -w 100 "$f" | head -20
    done
    keep=1
    echo "  kept: $scratch"
  fi
done
exit $status
