#!/usr/bin/env bash
# Usage: engines_test.sh PATH_TO_COEVO. Every command that simulates works in every engine of the
# table: each check below names MuJoCo (the default, which the other shell tests run unnamed) or
# the Bullet hinge world explicitly, and the results say which engine made them.
set -u
coevo=$1
work=$(mktemp -d)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null; rm -rf "$work"' EXIT
failures=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port, start_server

echo '{"engine": "ENGINE_MUJOCO"}' >"$work/mujoco.json"
echo '{"physics": {"engine": "ENGINE_MUJOCO"}}' >"$work/spec.json"

"$coevo" evaluate --robot spider17 --count 3 --seed 4 --steps 15 --threads 1 --params "$work/mujoco.json" >"$work/a.jsonl"
"$coevo" evaluate --robot spider17 --count 3 --seed 4 --steps 15 --threads 2 --params "$work/mujoco.json" >"$work/b.jsonl"
check "evaluate in MuJoCo gives the same bytes on 1 and 2 threads" cmp -s "$work/a.jsonl" "$work/b.jsonl"
check "evaluate in MuJoCo says so in every result, with MuJoCo's knobs and none of Bullet's" \
  python3 -c "
import json
lines = open('$work/a.jsonl').readlines()
assert len(lines) == 3, len(lines)
for line in lines:
    d = json.loads(line)
    p = d['params']
    assert p['engine'] == 'ENGINE_MUJOCO' and p['mujoco']['solver'] == 'MUJOCO_SOLVER_NEWTON', p
    assert 'solver_iterations' not in p and 'erp' not in p, p
    assert not d['failed'], d['failure_reason']
"
echo '{"engine": "ENGINE_BULLET_HINGE"}' >"$work/bullet.json"
"$coevo" evaluate --robot spider17 --count 3 --seed 4 --steps 15 --threads 1 --params "$work/bullet.json" >"$work/bullet.jsonl"
check "the same pairs in the Bullet hinge world give other distances, and say so" \
  python3 -c "
import json
mujoco = [json.loads(line) for line in open('$work/a.jsonl')]
bullet = [json.loads(line) for line in open('$work/bullet.jsonl')]
assert len(mujoco) == len(bullet) == 3, (len(mujoco), len(bullet))
assert all(d['params']['engine'] == 'ENGINE_BULLET_HINGE' and not d['failed'] for d in bullet), bullet
assert [d['distance_cm'] for d in mujoco] != [d['distance_cm'] for d in bullet]
"
"$coevo" evaluate --robot spider17 --count 3 --seed 4 --steps 15 --threads 1 >"$work/default.jsonl"
check "an unnamed engine is MuJoCo at 960 Hz" \
  python3 -c "
import json
p = json.loads(open('$work/default.jsonl').readline())['params']
assert p['engine'] == 'ENGINE_MUJOCO' and abs(p['timestep_s'] - 1 / 960) < 1e-15, p
"
echo '{"solver_iterations": 20}' >"$work/legacy.json"
check "a params file that sets a Bullet knob and names no engine is the Bullet hinge world's" \
  bash -c "'$coevo' evaluate --robot worm5 --count 1 --steps 5 --params '$work/legacy.json' | grep -q '\"engine\":\"ENGINE_BULLET_HINGE\"'"
echo '{"engine": "ENGINE_MUJOCO", "solver_iterations": 20}' >"$work/mixed.json"
check "a Bullet knob given to MuJoCo is refused naming the field" \
  bash -c "'$coevo' evaluate --robot worm5 --params '$work/mixed.json' 2>&1 >/dev/null | grep -q 'params.solver_iterations: a knob of engine bullet_hinge, not of mujoco'"
check "evaluate --trajectory records MuJoCo's bodies" \
  bash -c "'$coevo' evaluate --robot worm5 --steps 6 --params '$work/mujoco.json' --trajectory '$work/t.jsonl' >/dev/null && python3 -c \"
import json
t = json.loads(open('$work/t.jsonl').readline())
assert len(t['frames']) == 7 and len(t['frames'][2]['bodies']) == 10
assert t['params']['engine'] == 'ENGINE_MUJOCO'
\""

echo '{"engine": "ENGINE_BULLET_MULTIBODY"}' >"$work/multibody.json"
"$coevo" evaluate --robot quadruped16 --count 3 --seed 4 --steps 15 --threads 1 --params "$work/multibody.json" >"$work/m1.jsonl"
"$coevo" evaluate --robot quadruped16 --count 3 --seed 4 --steps 15 --threads 2 --params "$work/multibody.json" >"$work/m2.jsonl"
check "evaluate in the btMultiBody world gives the same bytes on 1 and 2 threads, and says so" \
  bash -c "cmp -s '$work/m1.jsonl' '$work/m2.jsonl' && grep -q ENGINE_BULLET_MULTIBODY '$work/m1.jsonl' && ! grep -q '\"failed\":true' '$work/m1.jsonl'"

run=(run --spec "$work/spec.json" --robot worm5 --generations 3 --population 4 --steps 20 --seed 2 --quiet)
"$coevo" "${run[@]}" --threads 1 --out "$work/r1" >/dev/null 2>&1
"$coevo" "${run[@]}" --threads 2 --out "$work/r2" >/dev/null 2>&1
check "run in MuJoCo writes the same history and best pair on 1 and 2 threads" \
  bash -c "cmp -s '$work/r1/history.csv' '$work/r2/history.csv' && cmp -s '$work/r1/best.json' '$work/r2/best.json'"
check "run in MuJoCo names its engine in spec.json and checks its best pair in MuJoCo at half the timestep" \
  python3 -c "
import json
s = json.load(open('$work/r1/spec.json'))
assert s['physics']['engine'] == 'ENGINE_MUJOCO', s['physics']
b = json.load(open('$work/r1/best.json'))
c = b['check']['params']
assert c['engine'] == 'ENGINE_MUJOCO' and abs(c['timestep_s'] - s['physics']['timestep_s'] / 2) < 1e-15, c
"
check "replay and report re-simulate a MuJoCo run" \
  bash -c "'$coevo' replay --run '$work/r1' --out '$work/r1.html' >/dev/null && '$coevo' report '$work/r1' >/dev/null && [ -s '$work/r1.html' ] && [ -s '$work/r1/report.html' ]"

cat >"$work/ladder.json" <<'JS'
{"rungs": [{"name": "mujoco 240 Hz", "params": {"engine": "ENGINE_MUJOCO", "timestep_s": 0.004166666666666667}},
           {"name": "bullet 240 Hz", "params": {"timestep_s": 0.004166666666666667, "solver_iterations": 10}},
           {"name": "multibody 240 Hz", "params": {"engine": "ENGINE_BULLET_MULTIBODY", "timestep_s": 0.004166666666666667}}],
 "reference": {"name": "mujoco 960 Hz", "params": {"engine": "ENGINE_MUJOCO", "timestep_s": 0.001041666666666667}}}
JS
check "physics-check rungs may name an engine, over a Bullet base" \
  bash -c "'$coevo' physics-check --robot worm5 --random-pairs 3 --ladder '$work/ladder.json' --threads 2 --out '$work/pc' >/dev/null 2>&1 && grep -q 'mujoco 240 Hz' '$work/pc/rungs.csv' && grep -q 'bullet 240 Hz' '$work/pc/rungs.csv' && grep -q 'multibody 240 Hz' '$work/pc/rungs.csv'"

check "compare runs the GA and an NLopt baseline in MuJoCo" \
  bash -c "'$coevo' compare --robot worm5 --evaluations 16 --population 4 --seeds 1 --steps 10 --algorithms ga,LN_COBYLA --params '$work/mujoco.json' --out '$work/cmp' --threads 2 >/dev/null 2>&1 && grep -rq ENGINE_MUJOCO '$work/cmp'"

# The service: an experiment in MuJoCo, driven by the server and by a worker, the same history.
start_server "$work/serve.err" "127.0.0.1:$(free_port)" --db "$work/serve.db" --threads 1 ||
  { echo "FAIL the server did not start"; cat "$work/serve.err"; exit 1; }
cat >"$work/experiment.json" <<'SPEC'
{"robot": "worm5", "generations": 2, "seed": 3, "configurationGa": {"populationSize": 4},
 "controllerGa": {"populationSize": 4}, "physics": {"controlSteps": 15, "engine": "ENGINE_MUJOCO"}}
SPEC
driven=$("$coevo" submit "$work/experiment.json" --server "$server" --watch 2>/dev/null | tail -1)
"$coevo" status "$driven" --history --server "$server" >"$work/driven.json" 2>/dev/null
check "serve runs an experiment in MuJoCo, its stored spec naming the engine" \
  bash -c "grep -q '\"COMPLETED\"' '$work/driven.json' && grep -q ENGINE_MUJOCO '$work/driven.json'"
id=$("$coevo" submit "$work/experiment.json" --no-run --server "$server" 2>/dev/null)
timeout 120 "$coevo" worker --server "$server" --experiment "$id" --threads 1 --batch 2 --max-backoff-s 0.2 2>"$work/worker.err"
"$coevo" status "$id" --history --server "$server" >"$work/worker.json" 2>/dev/null
check "a worker evaluates a MuJoCo experiment to the history the server-driven run has" \
  cmp -s <(grep -v '"id"\|"created_unix_s"' "$work/worker.json") <(grep -v '"id"\|"created_unix_s"' "$work/driven.json")

if [ $failures -gt 0 ]; then echo "$failures check(s) failed"; exit 1; fi
echo "all checks passed"
