#!/usr/bin/env bash
# Usage: external_population_test.sh PATH_TO_COEVO PATH_TO_COEVO_NLOPT_POPULATION. A population of
# the client's own: the C++ example (clients/cpp/examples/nlopt_population.cc, an NLopt loop in the
# client) drives the controllers of an experiment on a live coevo serve while the server's GA
# drives the motion sequences; run twice with the same seeds, it completes both times with the same
# history. Also the CLI's side: coevo status shows what an experiment awaits, coevo run refuses an
# external population, coevo algorithms lists it.
set -u
coevo=$1
example=$2
work=$(mktemp -d)
pids=()
trap 'kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
failures=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port, start_server

start_server "$work/serve.err" "127.0.0.1:$(free_port)" --db "$work/serve.db" --threads 1 ||
  { echo "FAIL the server did not start"; cat "$work/serve.err"; exit 1; }

for run in a b; do
  timeout 120 "$example" --server "$server" --generations 3 --population 4 --steps 20 --seed 3 --start-seed 7 \
    --history-out "$work/history-$run.json" >"$work/out-$run.txt" 2>"$work/err-$run.txt"
  echo "exit $?" >>"$work/out-$run.txt"
done
cat "$work/out-a.txt"
check "the NLopt-driven controllers complete the experiment" grep -q "COMPLETED: 24 evaluations" "$work/out-a.txt"
check "the example exits 0 once the experiment completed" grep -qx "exit 0" "$work/out-a.txt"
check "it reports each of the 3 generations" \
  bash -c "[ \$(grep -c '^generation [0-9]: best' '$work/out-a.txt') -eq 3 ]"
check "the history has a row per generation and population" \
  bash -c "[ \$(grep -c '\"population\"' '$work/history-a.json') -eq 6 ]"
check "the same seeds give the same history, byte for byte" cmp -s "$work/history-a.json" "$work/history-b.json"
check "the second run completes too" grep -q "COMPLETED: 24 evaluations" "$work/out-b.txt"

cat >"$work/external.json" <<'SPEC'
{"robot": "worm5", "generations": 2, "controllerOptimizer": "CONTROLLER_OPTIMIZER_EXTERNAL",
 "externalControllers": {"populationSize": 4}, "configurationGa": {"populationSize": 4},
 "physics": {"controlSteps": 10}}
SPEC
id=$("$coevo" submit "$work/external.json" --server "$server")
"$coevo" status "$id" --server "$server" >"$work/status.txt"
check "coevo status shows the genomes a server-driven run waits for" \
  grep -q "RUNNING .*awaits genomes: controllers generation 0 (4 of 4, 32 weights each)" "$work/status.txt"
"$coevo" cancel "$id" --server "$server" >/dev/null
check "a run waiting for genomes is cancelled like any other" \
  bash -c "'$coevo' status '$id' --server '$server' | grep -q CANCELLED"

"$coevo" run --spec "$work/external.json" --out "$work/run" --quiet 2>"$work/run.err"; rc=$?
check "coevo run refuses an external population (exit 2), naming the field, and writes nothing" \
  bash -c "[ $rc -eq 2 ] && grep -q 'spec.controller_optimizer: CONTROLLER_OPTIMIZER_EXTERNAL' '$work/run.err' && [ ! -e '$work/run' ]"
check "coevo algorithms lists the external row" bash -c "'$coevo' algorithms | grep -q '^external '"

if [ "$failures" -ne 0 ]; then
  echo "--- example a"; cat "$work/err-a.txt"; echo "--- server"; tail -20 "$work/serve.err"
  exit 1
fi
