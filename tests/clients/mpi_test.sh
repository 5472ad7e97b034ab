#!/usr/bin/env bash
# Usage: mpi_test.sh PATH_TO_COEVO. coevo run with its pairs on MPI worker ranks
# (mpirun -np 3: rank 0 and two workers) against one process with one thread: the same run
# directory byte for byte (summary.json but its timings), for a co-evolution and an NLopt run.
set -u
coevo=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
# Root in a container: Open MPI refuses root unless told; --oversubscribe: 3 ranks on 2 cores.
mpirun=(mpirun --allow-run-as-root --oversubscribe --bind-to none -np 3)

. "$(dirname "$0")/test_lib.sh"  # check, free_port

same_run() {  # same_run A B: the two run directories agree byte for byte, timings aside
  local a=$1 b=$2 f
  for f in spec.json history.csv best.json; do cmp -s "$a/$f" "$b/$f" || { echo "  $f differs"; return 1; }; done
  local timings='"(wall_s|evaluator_s|evaluations_per_s)"'
  cmp -s <(grep -vE "$timings" "$a/summary.json") <(grep -vE "$timings" "$b/summary.json") || {
    echo "  summary.json differs"; return 1; }
}

run_both() {  # run_both NAME ARGS...: the run under mpirun --evaluator mpi and with --threads 1
  local name=$1; shift
  "${mpirun[@]}" "$coevo" run "$@" --evaluator mpi --quiet --out "$work/$name-mpi" >"$work/$name-mpi.log" 2>&1 ||
    { echo "  mpirun failed:"; cat "$work/$name-mpi.log"; return 1; }
  "$coevo" run "$@" --threads 1 --quiet --out "$work/$name-one" >/dev/null 2>&1 || return 1
  same_run "$work/$name-mpi" "$work/$name-one"
}

check "a worm5 co-evolution on 2 worker ranks is byte-identical to one process" \
  run_both worm5 --robot worm5 --generations 2 --population 6 --seed 3
check "an NLopt run on quadruped16 on 2 worker ranks is byte-identical to one process" \
  run_both nlopt --robot quadruped16 --mode controllers --algorithm LN_COBYLA --generations 2 --population 4 --seed 5 --steps 40
# The ranks evaluate in whatever engine the spec names: the same bytes in each.
for engine in ENGINE_BULLET_HINGE ENGINE_BULLET_MULTIBODY; do
  echo "{\"physics\": {\"engine\": \"$engine\"}}" >"$work/$engine.json"
  check "a worm5 co-evolution in $engine on 2 worker ranks is byte-identical to one process" \
    run_both "$engine" --spec "$work/$engine.json" --robot worm5 --generations 2 --population 4 --seed 3 --steps 30
done

# A worker rank killed mid-run ends the job, naming the rank; --resume under mpirun then ends with
# the files of an uninterrupted run.
rank_pid() {  # rank_pid R: the pid of the coevo process that is rank R of the job
  local p
  for p in $(pgrep -x coevo); do
    tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$1" && { echo "$p"; return 0; }
  done
  return 1
}
lost_rank() {
  local flags=(run --robot worm5 --generations 8 --population 8 --steps 30 --seed 4 --quiet)
  "$coevo" "${flags[@]}" --threads 1 --out "$work/whole" >/dev/null 2>&1 || return 1
  "${mpirun[@]}" "$coevo" "${flags[@]}" --evaluator mpi --out "$work/lost" >"$work/lost.log" 2>&1 &
  local job=$! pid=""
  for _ in $(seq 200); do [ "$(cat "$work/lost/history.csv" 2>/dev/null | wc -l)" -ge 4 ] && break; sleep 0.05; done
  pid=$(rank_pid 2) || { echo "  no rank 2 found"; kill $job; return 1; }
  kill -KILL "$pid"
  wait $job
  local rc=$?
  [ $rc -ne 0 ] || { echo "  mpirun exited 0 after a lost rank"; return 1; }
  grep -q "rank 2" "$work/lost.log" || { echo "  the lost rank is not named:"; cat "$work/lost.log"; return 1; }
  "${mpirun[@]}" "$coevo" run --resume "$work/lost" --evaluator mpi --quiet >"$work/resume.log" 2>&1 ||
    { echo "  the resume failed:"; cat "$work/resume.log"; return 1; }
  same_run "$work/lost" "$work/whole" && cmp -s "$work/lost/checkpoint.binpb" "$work/whole/checkpoint.binpb"
}
check "a lost worker rank ends the job naming it, and --resume under mpirun ends as an uninterrupted run" lost_rank

# coevo serve under mpirun: its server-driven runs on the worker ranks, the same history as a
# server without MPI (all of the experiment but its id, which is random).
cat >"$work/spec.json" <<'SPEC'
{"robot": "linear7", "generations": 2, "seed": 4, "configurationGa": {"populationSize": 4},
 "controllerGa": {"populationSize": 4}, "physics": {"controlSteps": 30}}
SPEC
serve_and_run() {  # serve_and_run NAME EVALUATOR [LAUNCHER...]: a server, the spec run on it, its history
  local name=$1 evaluator=$2; shift 2
  "$@" "$coevo" serve --evaluator "$evaluator" --listen 127.0.0.1:0 --db "$work/$name.db" 2>"$work/$name.serve" &
  local pid=$! port=""
  for _ in $(seq 100); do
    port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/$name.serve")
    [ -n "$port" ] && break
    sleep 0.1
  done
  [ -n "$port" ] || { kill $pid; return 1; }
  local id
  id=$("$coevo" submit "$work/spec.json" --server 127.0.0.1:$port --watch | tail -1) &&
    "$coevo" status "$id" --history --server 127.0.0.1:$port >"$work/$name.history"
  local rc=$?
  kill -TERM $pid; wait $pid
  return $rc
}
serve_both() {
  serve_and_run one local &&
    serve_and_run mpi mpi "${mpirun[@]}" &&
    grep -q '"COMPLETED"' "$work/mpi.history" &&
    cmp -s <(grep -v '^ *"id": "exp-\|^ *"created_unix_s"' "$work/one.history") \
           <(grep -v '^ *"id": "exp-\|^ *"created_unix_s"' "$work/mpi.history")
}
check "coevo serve under mpirun runs a server-driven experiment on the worker ranks, same history" serve_both

"$coevo" run --robot worm5 --generations 1 --population 2 --evaluator mpi --quiet --out "$work/alone" >"$work/out" 2>"$work/err"
rc=$?
check "--evaluator mpi outside mpirun is refused, naming the flag, and leaves no run directory" \
  bash -c "[ $rc -ne 0 ] && grep -qF -- '--evaluator mpi: this process is not rank 0 of an MPI job' '$work/err' && [ ! -e '$work/alone' ]"
"$coevo" run --robot worm5 --generations 1 --population 2 --evaluator gpu --quiet >"$work/out" 2>"$work/err"
rc=$?
check "an unknown --evaluator is refused with the choices" \
  bash -c "[ $rc -eq 2 ] && grep -qF -- '--evaluator: unknown back end \"gpu\"; expected local or mpi' '$work/err'"

echo "$failures failed"
[ "$failures" -eq 0 ]
