#!/usr/bin/env bash
# The sanitizer and fuzzing checks (docs/TESTING.md); .ci/run runs them after scripts/test.sh.
#   asan  build-asan: clang, AddressSanitizer + UndefinedBehaviorSanitizer (COEVO_SANITIZE) and the
#         fuzz targets (COEVO_BUILD_FUZZ); what the unit tier runs is built (target coevo_unit_tier:
#         not the CLI) and the unit tier run (ctest -LE integration: every test but the integration
#         tier, which scripts/test.sh runs once; ASAN_INTEGRATION=1 builds everything and adds it)
#   tsan  build-tsan: clang, ThreadSanitizer; the service and registry tests alone (ctest -L service)
#         and the sanitizer checks (-L sanitizers)
#   fuzz  each libFuzzer target of build-asan for FUZZ_SECONDS (default 30) over its committed
#         corpus (tests/fuzz/corpus/TARGET); new inputs go to build-asan/fuzz/TARGET, crashes to
#         build-asan/fuzz/artifacts
# Any sanitizer report, crash, leak or failing test fails the script.
# Usage: scripts/sanitize.sh [asan] [tsan] [fuzz]   (none: all three). Needs scripts/setup.sh's
# packages (clang and libclang-rt-14-dev among them). Uses ccache when there is one.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(asan tsan fuzz)
jobs=$(nproc)
fuzz_seconds=${FUZZ_SECONDS:-30}
# libFuzzer's own seed: fixed, so that a CI run explores as the last one did and a finding is
# reproduced by running it again (FUZZ_SEED=0: a new seed each run, for exploring by hand).
fuzz_seed=${FUZZ_SEED:-1}
fuzz_targets=(spec robot motion params run_files tokens service)

configure=(-G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DCOEVO_BUILD_TESTS=ON
           -DCOEVO_BUILD_BENCH=OFF)
if command -v ccache >/dev/null; then configure+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# Reports stop the program (UBSan too: -fno-sanitize-recover), with a stack.
export ASAN_OPTIONS=detect_leaks=1:strict_init_order=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/sanitizers/lsan.supp
# ignore_noninstrumented_modules: the libraries not built with TSan (gRPC, abseil, protobuf) call
# memcpy and the like, which TSan intercepts, on memory they hand over in ways it cannot see.
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ignore_noninstrumented_modules=1 suppressions=$root/tests/sanitizers/tsan.supp"

stage() { echo "== sanitize: $* ($(date +%T))"; }

asan() {
  stage "asan: configure and build build-asan"
  cmake -S . -B build-asan "${configure[@]}" -DCOEVO_SANITIZE=address,undefined -DCOEVO_BUILD_FUZZ=ON >/dev/null
  local tier=(-LE integration) target=(--target coevo_unit_tier)
  [ "${ASAN_INTEGRATION:-0}" = 1 ] && tier=() && target=()
  cmake --build build-asan --parallel "$jobs" "${target[@]}"
  stage "asan: ctest ${tier[*]}"
  ctest --test-dir build-asan --output-on-failure --parallel "$jobs" --timeout 900 "${tier[@]}"
}

tsan() {
  stage "tsan: configure and build build-tsan (the service and registry tests)"
  cmake -S . -B build-tsan "${configure[@]}" -DCOEVO_SANITIZE=thread >/dev/null
  cmake --build build-tsan --parallel "$jobs" --target coevo_service_tests sanitizer_canary
  stage "tsan: ctest -L 'service|sanitizers'"
  ctest --test-dir build-tsan --output-on-failure --parallel "$jobs" --timeout 900 -L 'service|sanitizers'
}

fuzz_one() {  # fuzz_one TARGET: the target for fuzz_seconds; its log in build-asan/fuzz/TARGET.log
  local target=$1 out=build-asan/fuzz
  mkdir -p "$out/$target" "$out/artifacts"
  if build-asan/tests/fuzz/coevo_fuzz_"$target" -max_total_time="$fuzz_seconds" -seed="$fuzz_seed" -timeout=30 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$out/artifacts/$target-" "$out/$target" "tests/fuzz/corpus/$target" \
       >"$out/$target.log" 2>&1; then
    echo "ok   fuzz $target: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$out/$target.log" | grep -o '[0-9]*$') runs"
  else
    echo "FAIL fuzz $target (log build-asan/fuzz/$target.log, input in build-asan/fuzz/artifacts):"
    tail -60 "$out/$target.log"
    return 1
  fi
}

fuzz() {
  [ -d build-asan/tests/fuzz ] || { echo "sanitize: fuzz needs build-asan (run the asan stage first)" >&2; exit 1; }
  cmake --build build-asan --parallel "$jobs" --target $(printf 'coevo_fuzz_%s ' "${fuzz_targets[@]}")
  stage "fuzz: ${#fuzz_targets[@]} targets, ${fuzz_seconds} s each, $jobs at a time"
  export -f fuzz_one
  export fuzz_seconds fuzz_seed
  printf '%s\n' "${fuzz_targets[@]}" | xargs -P "$jobs" -I{} bash -c 'fuzz_one {}'
}

for s in "${stages[@]}"; do
  case $s in
    asan|tsan|fuzz) "$s" ;;
    *) echo "usage: scripts/sanitize.sh [asan] [tsan] [fuzz]" >&2; exit 2 ;;
  esac
done
stage "done"
