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
#         build-asan/fuzz/artifacts. The targets are laid in nproc lanes of equal time, so that no
#         core idles while the last target runs alone: a target that crosses a lane's end is
#         fuzzed in pieces, the first at the start of its lane, the next at the end of the next
#         lane (from the inputs the first found, with the next seed)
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
# ccache as scripts/setup.sh runs it: in depend mode, with the sloppiness that lets it cache the
# test sources here, which reuse a precompiled header (tests/precompiled.h).
if command -v ccache >/dev/null; then
  configure+=("-DCMAKE_CXX_COMPILER_LAUNCHER=env;CCACHE_DEPEND=1;CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime;ccache")
fi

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

fuzz_one() {  # fuzz_one TARGET SECONDS SEED PIECE: the target for SECONDS; its log build-asan/fuzz/TARGET[.PIECE].log
  local target=$1 seconds=$2 seed=$3 piece=$4 out=build-asan/fuzz
  local log=$out/$target.log name=$target
  [ "$piece" = 0 ] || { log=$out/$target.$piece.log; name="$target (piece $piece, $seconds s)"; }
  mkdir -p "$out/$target" "$out/artifacts"
  if build-asan/tests/fuzz/coevo_fuzz_"$target" -max_total_time="$seconds" -seed="$seed" -timeout=30 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$out/artifacts/$target-" "$out/$target" "tests/fuzz/corpus/$target" \
       >"$log" 2>&1; then
    echo "ok   fuzz $name: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs"
  else
    echo "FAIL fuzz $name (log $log, input in build-asan/fuzz/artifacts):"
    tail -60 "$log"
    return 1
  fi
}

# The plan: a line "LANE TARGET SECONDS SEED PIECE" per run, the targets in order over $jobs lanes
# of equal time (7 targets of 30 s on 2 cores: 105 s a lane, where 4 rounds took 120). PIECE is 0
# for a target run whole, 1, 2, ... for the pieces of one split between lanes. A lane runs its
# first pieces first and its later pieces last, so that on 2 cores a piece 2 starts after its
# piece 1 has ended.
fuzz_plan() {
  local total=$(( ${#fuzz_targets[@]} * fuzz_seconds )) lane=0
  local capacity=$(( (total + jobs - 1) / jobs ))
  local left=$capacity target need part run seed
  for target in "${fuzz_targets[@]}"; do
    need=$fuzz_seconds part=0
    [ "$need" -le "$left" ] || part=1
    while [ "$need" -gt 0 ]; do
      run=$(( need < left ? need : left ))
      seed=$fuzz_seed
      [ "$seed" = 0 ] || [ "$part" -le 1 ] || seed=$(( fuzz_seed + part - 1 ))
      echo "$lane $target $run $seed $part"
      need=$(( need - run )) left=$(( left - run ))
      [ "$part" = 0 ] || part=$(( part + 1 ))
      if [ "$left" -eq 0 ]; then lane=$(( lane + 1 )) left=$capacity; fi
    done
  done
}

fuzz() {
  [ -d build-asan/tests/fuzz ] || { echo "sanitize: fuzz needs build-asan (run the asan stage first)" >&2; exit 1; }
  cmake --build build-asan --parallel "$jobs" --target $(printf 'coevo_fuzz_%s ' "${fuzz_targets[@]}")
  stage "fuzz: ${#fuzz_targets[@]} targets, ${fuzz_seconds} s each, in $jobs lanes"
  local plan lane pids=() failed=0
  plan=$(fuzz_plan)
  for (( lane = 0; lane < jobs; ++lane )); do
    ( status=0
      while read -r _ target seconds seed piece; do
        fuzz_one "$target" "$seconds" "$seed" "$piece" || status=1
      done < <(awk -v lane="$lane" '$1 == lane { print ($5 == 1 ? 0 : $5 == 0 ? 1 : 2), $0 }' <<<"$plan" |
               sort -s -n -k1,1 | cut -d' ' -f2-)
      exit "$status" ) &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
  return "$failed"
}

for s in "${stages[@]}"; do
  case $s in
    asan|tsan|fuzz) "$s" ;;
    *) echo "usage: scripts/sanitize.sh [asan] [tsan] [fuzz]" >&2; exit 2 ;;
  esac
done
stage "done"
