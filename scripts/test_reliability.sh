#!/usr/bin/env bash
# The reliability checks (docs/reliability.md), with clang 14, each in a build of its own:
#   asan  the whole test suite under AddressSanitizer + LeakSanitizer + UBSan (lol_tests on the
#         scalar and the best SIMD target; every other test as in the normal build)
#   tsan  lol's tests (the concurrency test among them) under ThreadSanitizer, best SIMD target
#   fuzz  every libFuzzer harness in fuzz/ under ASan + UBSan, LOL_FUZZ_SECONDS in all (60)
# Any sanitizer report, fuzzer finding or failing test fails the script. Called by
# scripts/test.sh; by hand: scripts/test_reliability.sh [asan] [tsan] [fuzz] (default: all three).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

jobs=$(nproc)
fuzz_seconds=${LOL_FUZZ_SECONDS:-60}
steps=("$@")
((${#steps[@]})) || steps=(asan tsan fuzz)
summary=()

elapsed() { echo "$((SECONDS - $1)) s"; }

# The test presets (CMakePresets.json) carry ASAN_, UBSAN_ and TSAN_OPTIONS; the fuzzers get these.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:check_initialization_order=1:strict_init_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

for step in "${steps[@]}"; do
  start=$SECONDS
  case $step in
    asan | tsan)
      echo "== ${step}: configure, build, test (build/${step})"
      cmake --preset "$step" >/dev/null
      cmake --build --preset "$step" -j "$jobs"
      built=$(elapsed "$start")
      ctest --preset "$step" -j "$jobs"
      summary+=("${step}: build ${built}, build + tests $(elapsed "$start")")
      ;;
    fuzz)
      echo "== fuzz: configure, build, run each harness (build/fuzz, ${fuzz_seconds} s in all)"
      cmake --preset fuzz >/dev/null
      cmake --build --preset fuzz -j "$jobs"
      built=$(elapsed "$start")
      dir=build/fuzz
      rm -rf "$dir/seeds" "$dir/findings"
      mkdir -p "$dir/findings"
      # Seeds from the library under test (the loader's follow its saved format), besides the
      # committed ones; what a run adds to the corpus stays in build/fuzz/corpus.
      "$dir/fuzz/lol_fuzz_seeds" "$dir/seeds"
      harnesses=(loss operators light_cone histogram mask_estimator mask_load)
      seconds=$((fuzz_seconds / ${#harnesses[@]}))
      ((seconds > 0)) || seconds=1
      for h in "${harnesses[@]}"; do
        mkdir -p "$dir/corpus/$h"
        log=$dir/findings/$h.log
        if ! "$dir/fuzz/lol_fuzz_$h" -max_total_time="$seconds" -timeout=20 -print_final_stats=1 \
          -artifact_prefix="$dir/findings/$h-" "$dir/corpus/$h" "fuzz/corpus/$h" "$dir/seeds/$h" \
          >"$log" 2>&1; then
          tail -n 60 "$log"
          echo "fuzz: lol_fuzz_$h found a problem; the input is in $dir/findings/ (log: $log)"
          exit 1
        fi
        runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
        cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1)
        echo "fuzz: lol_fuzz_$h: ${runs:-?} inputs in ${seconds} s, ${cov:-cov: ?}, no finding"
      done
      summary+=("fuzz: build ${built}, build + ${fuzz_seconds} s of fuzzing $(elapsed "$start")")
      ;;
    *)
      echo "unknown step '$step': asan, tsan or fuzz" >&2
      exit 2
      ;;
  esac
done

echo "== reliability: all passed"
printf '   %s\n' "${summary[@]}"
