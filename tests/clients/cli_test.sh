#!/usr/bin/env bash
# Usage: cli_test.sh PATH_TO_COEVO. Each check prints its name; the first failure stops the run.
set -u
coevo=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port

# refuses NAME EXPECTED_MESSAGE ARGS...: coevo must exit 2, with the message on stderr, no crash.
refuses() {
  local name=$1 expected=$2; shift 2
  "$coevo" "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -eq 2 ] && grep -qF -- "$expected" "$work/err"; then
    echo "ok   refuses $name"
  else
    echo "FAIL refuses $name: exit $rc, stderr: $(cat "$work/err")"
    failures=$((failures + 1))
  fi
}

check "robots lists the four built-in robots with module counts" \
  bash -c "'$coevo' robots | grep -qE '^worm5 +5 modules' && '$coevo' robots | grep -qE '^spider17 +17 modules' && [ \$('$coevo' robots | wc -l) -eq 4 ]"

"$coevo" evaluate --robot worm5 --count 3 --seed 9 --steps 20 --threads 1 >"$work/a.jsonl"
"$coevo" evaluate --robot worm5 --count 3 --seed 9 --steps 20 --threads 2 >"$work/b.jsonl"
check "evaluate prints one JSON object per pair with distance_cm" \
  bash -c "[ \$(wc -l <'$work/a.jsonl') -eq 3 ] && python3 -c \"
import json,sys
for line in open('$work/a.jsonl'):
    d = json.loads(line); assert 'distance_cm' in d and 'params' in d and 'wall_s' not in d
\""
check "evaluate is byte-identical across processes and thread counts" cmp -s "$work/a.jsonl" "$work/b.jsonl"
"$coevo" evaluate --robot worm5 --count 3 --seed 10 --steps 20 >"$work/c.jsonl"
check "another seed gives other results" bash -c "[ \$(wc -l <'$work/c.jsonl') -eq 3 ] && ! cmp -s '$work/a.jsonl' '$work/c.jsonl'"

cat >"$work/robot.txtpb" <<'PB'
name: "pair"
modules { id: 0 }
modules { id: 1 }
connections { module_a: 0 face_a: 1 module_b: 1 face_b: 4 }
PB
cat >"$work/motions.json" <<'JS'
{"actions": [{"code": "ROTATE", "module": 0, "connector": 0, "angle_deg": 45}]}
JS
python3 -c "import json; print(json.dumps({'hidden_size': 5, 'weights': [0.1] * 32}))" >"$work/controller.json"
check "evaluate takes a robot file and genome files" \
  bash -c "'$coevo' evaluate --robot-file '$work/robot.txtpb' --motions '$work/motions.json' --controller '$work/controller.json' --steps 5 | grep -q '\"actions_applied\":1'"
check "evaluate --trajectory writes a frame per control step" \
  bash -c "'$coevo' evaluate --robot worm5 --steps 7 --trajectory '$work/t.jsonl' >/dev/null && python3 -c \"
import json
t = json.loads(open('$work/t.jsonl').readline())
assert len(t['frames']) == 8, len(t['frames'])
assert len(t['frames'][3]['bodies']) == 10
\""
check "evaluate --timing adds wall-clock figures" \
  bash -c "'$coevo' evaluate --robot worm5 --steps 3 --timing 2>/dev/null | grep -q wall_s"

refuses "an unknown robot" "unknown built-in robot 'worm6'" evaluate --robot worm6
refuses "a missing robot file, naming its flag" "--robot-file: $work/nope.json: cannot open file" evaluate --robot-file "$work/nope.json"
echo '{"actions": [{"code": "ROTATE", "module": 0, "angleDeg": "NaN"}]}' >"$work/bad_motions.json"
refuses "a motions file with a bad angle, naming the file and the field" \
  "--motions $work/bad_motions.json: motions.actions[0].angle_deg: nan is outside" evaluate --robot worm5 --motions "$work/bad_motions.json"
echo '{"modules": [{"id": 0}], "connections": [{"module_a": 0, "face_a": 1, "module_b": 3, "face_b": 4}]}' >"$work/bad_module.json"
refuses "an unknown module in a configuration" "connections[0].module_b: unknown module 3" evaluate --robot-file "$work/bad_module.json"
echo '{"modules": [{"id": 0}, {"id": 1}], "connections": [{"module_a": 0, "face_a": 9, "module_b": 1, "face_b": 4}]}' >"$work/bad_face.json"
refuses "an unknown face in a configuration" "connections[0].face_a: unknown face 9" evaluate --robot-file "$work/bad_face.json"
echo '{"modules": [{"id": 0}], "colour": 3}' >"$work/bad_field.json"
refuses "a configuration file with an unknown field" "bad_field.json: not a valid coevo.v1.Configuration" evaluate --robot-file "$work/bad_field.json"
python3 -c "import json; print(json.dumps({'weights': [0.1] * 31}))" >"$work/short.json"
refuses "a controller of the wrong length" "controller.weights: expected 32 weights" evaluate --robot worm5 --controller "$work/short.json"
python3 -c "import json; print(json.dumps({'weights': [0.1] * 5 + ['NaN'] + [0.1] * 26}))" >"$work/nan.json"
refuses "a NaN weight" "controller.weights[5]: nan is not finite" evaluate --robot worm5 --controller "$work/nan.json"
echo '{"actions": [{"code": "ROTATE", "module": 1, "connector": 0, "angle_deg": 150}]}' >"$work/angle.json"
refuses "an angle out of range" "actions[0].angle_deg: 150 is outside [-120, 120]" evaluate --robot worm5 --motions "$work/angle.json"
echo '{"actions": [{"code": "ROTATE", "module": 9, "connector": 0, "angle_deg": 10}]}' >"$work/module.json"
refuses "an action on an unknown module" "actions[0].module: unknown module 9" evaluate --robot worm5 --motions "$work/module.json"
echo '{"actions": [{"code": "CONNECT", "module": 1, "connector": 8}]}' >"$work/connector.json"
refuses "an unknown connector" "actions[0].connector: unknown connector 8" evaluate --robot worm5 --motions "$work/connector.json"
echo 'timestep_s: 0' >"$work/params.txtpb"
refuses "a non-positive timestep" "params.timestep_s: 0 must be positive" evaluate --robot worm5 --params "$work/params.txtpb"
refuses "a bad count" "--count" evaluate --robot worm5 --count 0
refuses "a count beyond what is built in memory" "--count: must be in 1..100000" evaluate --robot worm5 --count 2000000000
refuses "a negative thread count" "--threads" evaluate --robot worm5 --threads -1
refuses "a directory given as a spec" "$work: not a regular file" run --spec "$work"
check "a refused evaluation writes no trajectory file" \
  bash -c "'$coevo' evaluate --robot worm5 --controller '$work/nan.json' --trajectory '$work/none.jsonl' 2>/dev/null; [ ! -e '$work/none.jsonl' ]"

# coevo run: the run directory, determinism across thread counts, Ctrl-C, bad specs.
run_flags=(run --robot worm5 --generations 3 --population 6 --steps 15 --quiet)
"$coevo" "${run_flags[@]}" --threads 1 --out "$work/run1" >/dev/null
"$coevo" "${run_flags[@]}" --threads 2 --out "$work/run2" >/dev/null
check "run writes the resolved spec, the history, the best pair and a summary" \
  bash -c "for f in spec.json history.csv best.json summary.json; do [ -s '$work/run1/'\$f ] || exit 1; done; \
           grep -q '\"mutation_rate\": 0.15' '$work/run1/spec.json' && [ \$(wc -l <'$work/run1/history.csv') -eq 7 ]"
check "run gives the same CSV byte for byte with 1 and 2 threads" cmp -s "$work/run1/history.csv" "$work/run2/history.csv"
check "run gives the same best pair with 1 and 2 threads" cmp -s "$work/run1/best.json" "$work/run2/best.json"
"$coevo" "${run_flags[@]}" --mode controllers --out "$work/run3" >/dev/null
check "run in controllers mode has only the controller population" \
  bash -c "! grep -q '^configuration' '$work/run3/history.csv' && grep -q '^controllers,2,' '$work/run3/history.csv'"
"$coevo" "${run_flags[@]}" --mode joint --out "$work/run_joint" >/dev/null
check "run in joint mode evaluates one pair an index (6, then 4 children a generation), a row per part over the same credits" \
  bash -c "grep -q '\"mode\": \"MODE_JOINT\"' '$work/run_joint/spec.json' && \
           [ \"\$(grep '^configuration,2,' '$work/run_joint/history.csv' | cut -d, -f3-)\" = \
             \"\$(grep '^controllers,2,' '$work/run_joint/history.csv' | cut -d, -f3-)\" ] && \
           grep -q '\"evaluations\": \"14\"' '$work/run_joint/summary.json'"
refuses "a joint run with NLopt controllers" "is not for MODE_JOINT" "${run_flags[@]}" --mode joint --algorithm LN_SBPLX --out "$work/run_joint_nlopt"
"$coevo" run --robot worm5 --generations 200 --population 16 --steps 30 --quiet --out "$work/run4" >/dev/null &
pid=$!
for _ in $(seq 50); do [ -s "$work/run4/history.csv" ] && break; sleep 0.2; done
kill -INT $pid; wait $pid; rc=$?
check "Ctrl-C stops a run cleanly (exit 130) with consistent files" \
  bash -c "[ $rc -eq 130 ] && grep -q '\"stop_reason\": \"cancelled\"' '$work/run4/summary.json' && \
           [ \$(wc -l <'$work/run4/history.csv') -ge 3 ] && ! ls '$work/run4/'*.tmp 2>/dev/null"
resume_flags=(run --robot worm5 --generations 8 --population 8 --steps 30 --seed 4 --quiet)
"$coevo" "${resume_flags[@]}" --out "$work/whole" >/dev/null
"$coevo" "${resume_flags[@]}" --threads 1 --out "$work/cut" >/dev/null &
pid=$!
for _ in $(seq 100); do [ "$(cat "$work/cut/history.csv" 2>/dev/null | wc -l)" -ge 5 ] && break; sleep 0.05; done
kill -INT $pid; wait $pid; cut_rc=$?
"$coevo" run --resume "$work/cut" --quiet >/dev/null
# Exit 130: the run was cut, so the resume had generations left to run (a run that ended before
# the signal would make the comparison one of a finished run with itself).
check "run --resume continues an interrupted run to the files of an uninterrupted one" \
  bash -c "[ $cut_rc -eq 130 ] && cmp -s '$work/cut/history.csv' '$work/whole/history.csv' && cmp -s '$work/cut/best.json' '$work/whole/best.json' && \
           cmp -s '$work/cut/checkpoint.binpb' '$work/whole/checkpoint.binpb'"
"$coevo" "${resume_flags[@]}" --threads 1 --out "$work/killed" >/dev/null &
pid=$!
for _ in $(seq 100); do [ "$(cat "$work/killed/history.csv" 2>/dev/null | wc -l)" -ge 5 ] && break; sleep 0.05; done
kill -KILL $pid; wait $pid 2>/dev/null; killed_rc=$?
"$coevo" run --resume "$work/killed" --quiet >/dev/null
check "run --resume after SIGKILL ends with the files of an uninterrupted run" \
  bash -c "[ $killed_rc -eq 137 ] && cmp -s '$work/killed/history.csv' '$work/whole/history.csv' && cmp -s '$work/killed/best.json' '$work/whole/best.json' && \
           cmp -s '$work/killed/checkpoint.binpb' '$work/whole/checkpoint.binpb' && ! ls '$work/killed/'*.tmp 2>/dev/null"
refuses "--resume with spec flags" "--resume: the run's spec and directory are those of $work/cut; give no" run --resume "$work/cut" --seed 9
refuses "a run directory that already holds a run" "already holds a run" "${run_flags[@]}" --out "$work/run1"
echo '{"configurationGa": {"mutationRate": 1.5}}' >"$work/bad_spec.json"
refuses "a spec with a mutation rate above 1" "spec.configuration_ga.mutation_rate" run --spec "$work/bad_spec.json"
echo '{"robot": "worm5", "physics": {"timestepS": -1}}' >"$work/bad_physics.json"
refuses "a spec with a negative timestep" "spec.physics: params.timestep_s" run --spec "$work/bad_physics.json"
refuses "an unknown NLopt algorithm" "nlopt.algorithm" run --algorithm GN_NOPE --generations 1
echo '{"controllerGa": {"populationSize": 50000}}' >"$work/big.json"
refuses "a population over the limit" "spec.controller_ga.population_size: 50000 is more than the limit" run --spec "$work/big.json"
check "algorithms lists the GA and the NLopt baselines" \
  bash -c "for a in ga GN_CRS2_LM GN_ISRES GN_ESCH GN_DIRECT_L LN_BOBYQA LN_COBYLA LN_SBPLX LN_NELDERMEAD; do \
             '$coevo' algorithms | grep -q \"^\$a \" || exit 1; done"

# coevo plot
check "plot draws a PNG of the best distance per generation" \
  bash -c "'$coevo' plot '$work/run1' '$work/run3' --out '$work/fitness.png' >/dev/null && \
           [ \"\$(head -c 8 '$work/fitness.png' | od -An -tx1 | tr -d ' ')\" = 89504e470d0a1a0a ]"
refuses "plotting a directory without results" "not a run directory with results" plot "$work"

# coevo paper and coevo compare, at toy budgets.
study="$work/paper/g1-p4-s8"
mkdir -p "$work/doc"
printf '# Results\n\nText before.\n\n<!-- coevo paper g1-p4-s8: begin (written by coevo paper --markdown) -->\nold table\n<!-- coevo paper g1-p4-s8: end -->\n\nText after.\n' \
  >"$work/doc/RESULTS.md"
paper_toy=(paper --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out "$work/paper")
"$coevo" "${paper_toy[@]}" --markdown "$work/doc/RESULTS.md" >/dev/null 2>"$work/paper.err"
check "paper says after each run how many of its runs are done and how long the rest take at their pace" \
  bash -c "[ \$(grep -cE '^  [0-9]+ of 18 runs done' '$work/paper.err') -eq 18 ] && \
           grep -qE '^  1 of 18 runs done; [0-9]+ evaluations left, about [0-9.]+ (second|seconds|minutes|hours) at [0-9.]+ evaluations/s\$' '$work/paper.err' && \
           grep -qx '  18 of 18 runs done' '$work/paper.err'"
check "paper keeps a run directory with its small files per robot, arm and seed" \
  bash -c "[ \$(ls -d '$study'/*-seed* | wc -l) -eq 18 ] && \
           for r in worm5 linear7; do for d in controllers-seed{1,2,3} coevolution-seed100{1,2,3} controllers-equal-seed200{1,2,3}; do \
             for f in spec.json history.csv summary.json best.json; do [ -s '$study'/\$r-\$d/\$f ] || exit 1; done; \
           done; done"
check "paper gives the controllers at equal evaluations the co-evolution's evaluations, in twice the generations" \
  bash -c "grep -q '\"evaluations\": \"4\"' '$study/worm5-controllers-seed1/summary.json' && \
           grep -q '\"evaluations\": \"8\"' '$study/worm5-coevolution-seed1001/summary.json' && \
           grep -q '\"evaluations\": \"8\"' '$study/worm5-controllers-equal-seed2001/summary.json' && \
           grep -q '\"generations\": 2,' '$study/worm5-controllers-equal-seed2001/summary.json' && \
           grep -q '\"evaluations\": \"8\"' '$study/worm5-controllers-equal-seed2001/spec.json' && \
           grep -q '\"seed\": \"2001\"' '$study/worm5-controllers-equal-seed2001/spec.json'"
check "paper tabulates final bests beside their impulses and check distances, per arm with its budget" \
  bash -c "grep -qE '^\| worm5 \| controllers \| 1 x 4 = 4 \| 3 \| [0-9.]+ \[[0-9., ]+\] \| 20.96 \| [0-9.e+-]+ \[' '$study/paper.md' && \
           grep -qE '^\| linear7 \| controllers, equal evaluations \| 2 x 4 = 8 \| 3 \| ' '$study/paper.md' && \
           grep -qE '^\| worm5 \| co-evolution \| 1 x 4 = 8 \| 3 \| [0-9.]+ \[[0-9., ]+\] \| 54.48 \|' '$study/paper.md' && \
           grep -qE '^\| worm5 \| co-evolution \| 1003 \| [0-9.]+ \| [0-9.e+-]+ \| [0-9.-]+ \| [0-9.-]+ \| [0-9.]+ \| [0-9.]+ \| -?[0-9.]+ \| 8 \|' '$study/paper.md'"
check "paper re-simulates every best pair once in the second engine, at its converging setting, and keeps it" \
  bash -c "[ \$(ls '$study'/*-seed*/second_engine.json | wc -l) -eq 18 ] && \
           grep -q '\"engine\": \"ENGINE_BULLET_HINGE\"' '$study/linear7-controllers-equal-seed2003/second_engine.json' && \
           grep -q '\"solver_iterations\": 150' '$study/linear7-controllers-equal-seed2003/second_engine.json' && \
           grep -qE '^\| worm5 \| [0-9]+ \| -?[0-9.]+ \| [0-9.]+ \|\$' '$study/paper.md'"
check "paper measures every best pair over the second half of its run and counts the runs whose best pair locomotes" \
  bash -c "grep -q '\"second_half_distance_cm\"' '$study/worm5-controllers-seed2/best.json' && \
           grep -qE '^\| worm5 \| controllers \| 1 x 4 = 4 \| 3 \| .* \| [0-3] of 3 \| [0-9.]+ \[[0-9., ]+\] \| -?[0-9.]+ \[[0-9., -]+\] \| [0-9]+ \| [0-9.]+ \|\$' '$study/paper.md'"
check "paper re-simulates every best pair once turned 45 degrees about the vertical at the runs' physics, and keeps it" \
  bash -c "[ \$(ls '$study'/*-seed*/turned.json | wc -l) -eq 18 ] && \
           grep -q '\"heading_deg\": 45' '$study/worm5-coevolution-seed1002/turned.json' && \
           ! grep -q 'ENGINE_BULLET' '$study/worm5-coevolution-seed1002/turned.json'"
test_row='\| 3 / 3 \| [0-9.]+ \| [0-9.e-]+ \| (exact|normal, tie and continuity corrected) \| [0-9.e-]+ \| [0-9.]+ \| [+-][0-9.]+ \[[0-9.-]+, [0-9.-]+\] \| (better|worse|no difference detected) \|$'
# Five comparisons a robot; the co-evolution read at the protocol's 4 evaluations has no generation
# that ended within them (its first made 8), so that row tests nothing here.
check "paper tests five comparisons per robot, the A/A row among them: U, p, method, p after Holm, A12, the interval and a verdict" \
  bash -c "grep -qF '| robot | first against second | runs | U (W+) | p | method | p after Holm | A12 | difference of medians [95% CI] (cm) | verdict |' '$study/paper.md' && \
           [ \$(sed -n '/^#### Tests\$/,/^#### Tests at the check physics\$/p' '$study/paper.md' | grep -cE '^\| (worm5|linear7) \| [^|]+ $test_row') -eq 8 ] && \
           grep -qE '^\| worm5 \| co-evolution at the protocol.s controllers. evaluations \(half its budget\) against them \| 0 / 3 \| - \|' '$study/paper.md' && \
           grep -qE '^\| linear7 \| A/A: controllers at equal evaluations, read at the protocol.s budget, against the protocol.s controllers $test_row' '$study/paper.md' && \
           grep -q '^\*\*The primary endpoint\*\*' '$study/paper.md'"
# Every table of tests after the first: six testable rows (three comparisons, two robots) and four
# that read a run part way, where no best pair is kept.
secondary_tests_ok() {
  local t section
  for t in 'Tests at the check physics' 'Tests over the second half of the run' 'Tests in the second engine' 'Tests with the robot turned 45°'; do
    section=$(awk -v title="#### $t" '$0 == title {on = 1; next} /^####/ {on = 0} on' "$study/paper.md")
    [ "$(grep -cE "^\| (worm5|linear7) \| [^|]+ $test_row" <<<"$section")" -eq 6 ] || return 1
    [ "$(grep -c 'no best pair kept part way' <<<"$section")" -eq 4 ] || return 1
  done
}
check "paper repeats the tests at the check physics, over the second half, in the second engine and turned, where a best pair is kept" \
  secondary_tests_ok
check "paper gives the verdicts of the primary endpoint, the protocol and the A/A row under every measure, and the paper's beside" \
  bash -c "[ \$(grep -cE '^\| (worm5|linear7) \| [^|]+ \| \*\*[a-z ]+\*\* \(p .*\) \| ' '$study/paper.md') -eq 6 ] && \
           grep -qE '^\| worm5 \| 20.96 / 54.48: co-evolution better \| [0-9.]+ \[[0-9., ]+\] \| [0-9.]+ \[[0-9., ]+\] \| (better|worse|no difference detected): (agrees|differs) \| [a-z ,]+ \|\$' '$study/paper.md'"
check "paper draws the curves against evaluations and a box plot of the final bests per robot" \
  bash -c "for f in worm5.png worm5-box.png linear7.png linear7-box.png; do \
             [ \"\$(head -c 8 '$study'/\$f | od -An -tx1 | tr -d ' ')\" = 89504e470d0a1a0a ] || exit 1; done"
check "paper --markdown replaces its section between the markers and keeps the rest" \
  bash -c "grep -q '^Text before.\$' '$work/doc/RESULTS.md' && grep -q '^Text after.\$' '$work/doc/RESULTS.md' && \
           ! grep -q '^old table' '$work/doc/RESULTS.md' && grep -qF '| p after Holm |' '$work/doc/RESULTS.md' && \
           grep -qF '](../paper/g1-p4-s8/worm5-box.png)' '$work/doc/RESULTS.md' && \
           [ \$(grep -c 'coevo paper g1-p4-s8: begin' '$work/doc/RESULTS.md') -eq 1 ]"
cp "$work/doc/RESULTS.md" "$work/doc/RESULTS.first.md"
cp "$study/paper.md" "$work/paper.first.md"
"$coevo" "${paper_toy[@]}" --markdown "$work/doc/RESULTS.md" >/dev/null 2>"$work/paper.again.err"
check "paper reuses every completed run and writes the same table byte for byte" \
  bash -c "[ \$(grep -c '^reusing' '$work/paper.again.err') -eq 18 ] && ! grep -q '^running' '$work/paper.again.err' && \
           cmp -s '$work/doc/RESULTS.md' '$work/doc/RESULTS.first.md' && cmp -s '$study/paper.md' '$work/paper.first.md'"
cp -r "$work/paper" "$work/paper-copy"
check "paper --no-run regenerates the table from the run directories alone, byte for byte" \
  bash -c "'$coevo' paper --no-run --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out '$work/paper-copy' >/dev/null 2>&1 && \
           cmp -s '$work/paper-copy/g1-p4-s8/paper.md' '$work/paper.first.md'"
check "paper --no-run counts the runs not there yet" \
  bash -c "'$coevo' paper --no-run --seeds 4 --generations 1 --population 4 --steps 8 --robots worm5 --out '$work/paper-copy' >/dev/null 2>&1 && \
           grep -qE '^\| worm5 \| controllers \| 1 x 4 = 4 \| 3 of 4 \|' '$work/paper-copy/g1-p4-s8/paper.md' && \
           grep -q '^3 runs are not there yet' '$work/paper-copy/g1-p4-s8/paper.md' && \
           [ ! -e '$work/paper-copy/g1-p4-s8/worm5-controllers-seed4' ] && [ ! -e '$work/paper-copy/g1-p4-s8/worm5-coevolution-seed1004' ]"
cp -r "$work/paper" "$work/paper-measure"
rm "$work/paper-measure/g1-p4-s8/worm5-coevolution-seed1002/turned.json" "$work/paper-measure/g1-p4-s8/linear7-controllers-seed3/second_engine.json"
check "paper --no-run simulates nothing: a run whose measure is not there has none in the tables" \
  bash -c "'$coevo' paper --no-run --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out '$work/paper-measure' >/dev/null 2>&1 && \
           [ ! -e '$work/paper-measure/g1-p4-s8/worm5-coevolution-seed1002/turned.json' ] && \
           [ ! -e '$work/paper-measure/g1-p4-s8/linear7-controllers-seed3/second_engine.json' ] && \
           ! cmp -s '$work/paper-measure/g1-p4-s8/paper.md' '$work/paper.first.md'"
check "paper --no-run --measure simulates the measures the runs lack, the same bits, and runs none missing" \
  bash -c "'$coevo' paper --no-run --measure --seeds 4 --generations 1 --population 4 --steps 8 --robots worm5 --out '$work/paper-measure' >/dev/null 2>&1 && \
           [ ! -e '$work/paper-measure/g1-p4-s8/worm5-controllers-seed4' ] && \
           '$coevo' paper --no-run --measure --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out '$work/paper-measure' >/dev/null 2>'$work/measure.err' && \
           ! grep -q '^running' '$work/measure.err' && \
           cmp -s '$work/paper-measure/g1-p4-s8/worm5-coevolution-seed1002/turned.json' '$study/worm5-coevolution-seed1002/turned.json' && \
           cmp -s '$work/paper-measure/g1-p4-s8/linear7-controllers-seed3/second_engine.json' '$study/linear7-controllers-seed3/second_engine.json' && \
           cmp -s '$work/paper-measure/g1-p4-s8/paper.md' '$work/paper.first.md'"
cp -r "$work/paper" "$work/paper-nocheck"
python3 -c "
import json; p = '$work/paper-nocheck/g1-p4-s8/worm5-coevolution-seed1002/summary.json'
d = json.load(open(p)); del d['best_check_distance_cm']; del d['best_kept_fraction']; json.dump(d, open(p, 'w'))"
check "paper tests the check physics on the check distances: a run without one is left out there only" \
  bash -c "'$coevo' paper --no-run --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5 --out '$work/paper-nocheck' >/dev/null 2>&1 && \
           sed -n '/^#### Tests\$/,/^#### Tests at the check physics\$/p' '$work/paper-nocheck/g1-p4-s8/paper.md' | \
             grep -qE '^\| worm5 \| co-evolution against controllers, the paper.s protocol \(equal generations\) \| 3 / 3 \|' && \
           sed -n '/^#### Tests at the check physics\$/,/^#### Tests over/p' '$work/paper-nocheck/g1-p4-s8/paper.md' | \
             grep -qE '^\| worm5 \| co-evolution against controllers, the paper.s protocol \(equal generations\) \| 2 / 3 \|'"
check "paper checks a reused run that ended without its best pair checked, and tabulates it as before" \
  bash -c "'$coevo' paper --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out '$work/paper-nocheck' >/dev/null 2>'$work/nocheck.err' && \
           [ \$(grep -c '(its best pair checked now)\$' '$work/nocheck.err') -eq 1 ] && \
           grep -q 'worm5-coevolution-seed1002 (its best pair checked now)' '$work/nocheck.err' && \
           cmp -s '$work/paper-nocheck/g1-p4-s8/paper.md' '$work/paper.first.md'"
python3 -c "
import json; p = '$work/paper-copy/g1-p4-s8/worm5-coevolution-seed1002/spec.json'
d = json.load(open(p)); d['physics']['friction'] = 0.5; json.dump(d, open(p, 'w'))"
check "paper refuses a completed run of another spec under its name" \
  bash -c "! '$coevo' paper --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5 --out '$work/paper-copy' >/dev/null 2>'$work/other.err' && \
           grep -q 'worm5-coevolution-seed1002 holds a completed run of another spec (modified: physics.friction' '$work/other.err'"
"$coevo" paper --seeds 2 --generations 1 --population 4 --steps 8 --robots worm5 --ablations --arms coevolution,joint \
  --out "$work/paper-ablations" >/dev/null 2>&1
check "paper --arms runs only the arms it names" \
  bash -c "[ \"\$(cd '$work/paper-ablations/g1-p4-s8' && ls -d worm5-*-seed* | tr '\n' ' ')\" = \
             'worm5-coevolution-seed1001 worm5-coevolution-seed1002 worm5-joint-seed6001 worm5-joint-seed6002 ' ] && \
           grep -q '^| worm5 | one GA over the joint genome, equal evaluations | 3 x 4 = 8 | 2 |' '$work/paper-ablations/g1-p4-s8/paper.md'"
# A run directory left by an interrupted run it cannot resume is cleared and run again, also under a
# name a shell would read differently (the study once cleared it with `rm -rf '...'`).
quoted="$work/Bob's paper"
mkdir -p "$quoted/g1-p4-s8/worm5-controllers-seed1"
echo '{}' >"$quoted/g1-p4-s8/worm5-controllers-seed1/spec.json"
check "paper clears a run directory it cannot resume, whatever its name, and runs it again" \
  bash -c "'$coevo' paper --seeds 1 --generations 1 --population 4 --steps 8 --robots worm5 --out \"\$1\" >/dev/null 2>&1 && \
           grep -q evaluation_budget \"\$1/g1-p4-s8/worm5-controllers-seed1/summary.json\"" _ "$quoted"
refuses "paper --arms with an arm not in the design" "--arms: unknown arm" paper --seeds 1 --generations 1 --population 4 --steps 8 \
  --robots worm5 --arms coevolutoin --out "$work/paper-ablations"
check "paper --shard K/N runs only every N-th seed from K, every arm of each, the ablations with their co-evolution" \
  bash -c "'$coevo' paper --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5 --ablations --shard 2/2 \
             --out '$work/paper-shard' >/dev/null 2>&1 && \
           [ \"\$(cd '$work/paper-shard/g1-p4-s8' && LC_ALL=C ls -d worm5-*-seed* | tr '\n' ' ')\" = \
             'worm5-coevolution-random-configurations-seed5002 worm5-coevolution-seed1002 worm5-controllers-coevolved-pose-seed3002 worm5-controllers-equal-seed2002 worm5-controllers-random-pose-seed4002 worm5-controllers-seed2 worm5-joint-seed6002 ' ]"
refuses "paper --shard with more shards than seeds" "--shard: 1/4: 4 shards of 3 seeds" paper --seeds 3 --generations 1 \
  --population 4 --steps 8 --robots worm5 --shard 1/4 --out "$work/paper-shard"
"$coevo" paper --seeds 2 --generations 1 --population 4 --steps 8 --robots worm5 --ablations --out "$work/paper-ablations" \
  >/dev/null 2>&1
ablations="$work/paper-ablations/g1-p4-s8"
python3 -c "
import json
best = json.load(open('$ablations/worm5-coevolution-seed1002/best.json'))
json.dump(best['pair']['motions'], open('$work/coevolved-motions.json', 'w'))
json.dump(best['pair']['controller'], open('$work/coevolved-controller.json', 'w'))
json.dump(json.load(open('$ablations/worm5-controllers-coevolved-pose-seed3002/spec.json'))['configuration'],
          open('$work/coevolved-pose.json', 'w'))"
echo '{"actions": []}' >"$work/no-motions.json"
# The distances and the peak impulse of `coevo evaluate ARGS...` (its action outcomes differ: the posed
# robot applies no actions).
evaluated() {
  "$coevo" evaluate "$@" | python3 -c "
import json, sys
e = json.load(sys.stdin)
print(repr([e[k] for k in ('distance_cm', 'net_distance_cm', 'second_half_distance_cm', 'peak_contact_impulse')]))"
}
posed_is_coevolved() {
  local coevolved posed
  coevolved=$(evaluated --robot worm5 --motions "$work/coevolved-motions.json" --controller "$work/coevolved-controller.json" --steps 8)
  posed=$(evaluated --robot-file "$work/coevolved-pose.json" --motions "$work/no-motions.json" --controller "$work/coevolved-controller.json" --steps 8)
  [ -n "$coevolved" ] && [ "$coevolved" = "$posed" ] &&
    grep -q '"name": "worm5 posed by worm5-coevolution-seed1002"' "$ablations/worm5-controllers-coevolved-pose-seed3002/spec.json" &&
    grep -q '"name": "worm5 posed at random (seed 4002)"' "$ablations/worm5-controllers-random-pose-seed4002/spec.json"
}
check "paper --ablations starts controllers from the co-evolved pose of the same seed index: the same robot, bit for bit" \
  posed_is_coevolved
check "paper --ablations tests co-evolution against the posed controllers, random configurations and the joint GA, and the poses against the base" \
  bash -c "[ \$(sed -n '/^#### Tests\$/,/^#### Tests at the check physics\$/p' '$ablations/paper.md' | grep -cE '^\| worm5 \| ablation: [^|]+ \| 2 / 2 \| ') -eq 6 ] && \
           grep -qE '^\| worm5 \| controllers from a random pose, equal evaluations \| 2 x 4 = 8 \| 2 \| ' '$ablations/paper.md' && \
           ! grep -q 'ablation' '$study/paper.md'"
check "paper --ablations tests co-evolution against its own pose's controllers pair by pair, the other rows as two samples" \
  bash -c "grep -qE '^\| worm5 \| ablation: co-evolution against controllers from its own best pose \| 2 / 2 \| [0-9.-]+ \| [0-9.e-]+ \| signed-rank, [a-z, ]+, paired by seed \| ' '$ablations/paper.md' && \
           [ \$(grep -c 'paired by seed' '$ablations/paper.md') -eq 5 ]"
paper_flags=(paper --seeds 1 --generations 12 --population 6 --steps 8 --robots worm5 --out "$work/paper-cut")
"$coevo" "${paper_flags[@]}" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 200); do [ "$(cat "$work"/paper-cut/g12-p6-s8/worm5-*/history.csv 2>/dev/null | wc -l)" -ge 4 ] && break; sleep 0.05; done
kill -INT $pid; wait $pid
cut_run=$(ls -d "$work"/paper-cut/g12-p6-s8/worm5-* | head -1)
"$coevo" "${paper_flags[@]}" 2>"$work/paper-cut.err" >/dev/null
"$coevo" run --spec "$cut_run/spec.json" --quiet --out "$work/paper-whole" >/dev/null
check "paper resumes an interrupted run to the files of an uninterrupted one" \
  bash -c "grep -q 'resuming $cut_run' '$work/paper-cut.err' && cmp -s '$cut_run/history.csv' '$work/paper-whole/history.csv' && \
           cmp -s '$cut_run/best.json' '$work/paper-whole/best.json'"
"$coevo" compare --algorithms ga,LN_COBYLA --evaluations 16 --population 4 --seeds 2 --steps 8 --target 0.5 \
  --out "$work/compare" >/dev/null 2>&1
check "compare writes final distances, evaluations to the target and convergence curves" \
  bash -c "grep -qE '^\| ga \| [0-9.]+ \[' '$work/compare/compare.md' && grep -qE '^\| LN_COBYLA \| ' '$work/compare/compare.md' && \
           [ -s '$work/compare/compare.png' ]"
refuses "compare with an unknown algorithm" "nlopt.algorithm" compare --algorithms GN_NOPE --evaluations 4 --out "$work/cmp2"
refuses "compare checks every algorithm before it runs any" "nlopt.algorithm" \
  compare --algorithms ga,GN_NOPE --evaluations 4 --population 4 --seeds 1 --steps 4 --out "$work/cmp3"
check "so a misspelled algorithm leaves no run and no directory behind" bash -c "[ ! -e '$work/cmp3' ]"
refuses "compare with a target that is not a positive distance" "--target: nan must be a positive distance" \
  compare --algorithms ga --target nan --evaluations 4 --out "$work/cmp4"
refuses "a misspelled flag, naming the command's nearest one" "--generation: did you mean --generations?" \
  run --generation 2 --robot worm5 --out "$work/misspelled"

# Studies at other physics than the defaults: --params, and a study directory named by the physics.
echo '{"timestepS": 0.0010416666666666667, "solverIterations": 20}' >"$work/finer.json"
echo '{"timestepS": 0.0010416666666666667, "solverIterations": 20, "friction": 0.6}' >"$work/finer_friction.json"
paper_finer=(paper --seeds 1 --generations 1 --population 4 --steps 8 --robots worm5 --out "$work/paper-physics")
"$coevo" "${paper_finer[@]}" --params "$work/finer.json" >/dev/null 2>&1
"$coevo" "${paper_finer[@]}" --params "$work/finer_friction.json" >/dev/null 2>&1
check "paper --params runs every run at that physics, in a directory named by its rate and iterations" \
  bash -c "python3 -c \"
import json
d = json.load(open('$work/paper-physics/g1-p4-s8-960hz-20it/worm5-coevolution-seed1001/spec.json'))['physics']
assert d['solver_iterations'] == 20 and abs(d['timestep_s'] - 1 / 960) < 1e-12 and d['control_steps'] == 8, d
\" && grep -q 'timestep 0.00104167 s, 8 control steps of 0.1 s, settle 0.5 s, 20 solver iterations' \
           '$work/paper-physics/g1-p4-s8-960hz-20it/paper.md' && \
           grep -q 'Check physics: timestep 0.000520833 s, 60 solver iterations' '$work/paper-physics/g1-p4-s8-960hz-20it/paper.md'"
check "paper --params with other fields changed adds a hash of them, so that studies never mix" \
  bash -c "ls -d '$work'/paper-physics/g1-p4-s8-960hz-20it-x* | grep -qE -- '-960hz-20it-x[0-9a-f]{8}\$' && \
           [ \$(ls '$work/paper-physics' | wc -l) -eq 2 ]"
echo '{"solverIterations": 0}' >"$work/no_iterations.json"
refuses "paper --params with physics that does not validate" "--params $work/no_iterations.json: params.solver_iterations" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "$work/no_iterations.json" --out "$work/paper-bad"
check "paper --params that does not validate leaves no study directory" bash -c "[ ! -e '$work/paper-bad' ]"
refuses "paper --params of a file that is not there" "--params: $work/none.json" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "$work/none.json" --out "$work/paper-bad"
# A physics per robot: each robot's runs in the directory of its physics, one table over the robots.
rm -f "$work"/paper-physics/g1-p4-s8-960hz-20it/worm5*.png
paper_mixed=(paper --seeds 1 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --out "$work/paper-physics"
  --params "worm5=$work/finer.json")
"$coevo" "${paper_mixed[@]}" --markdown "$work/doc/MIXED.md" >/dev/null 2>"$work/paper-mixed.err"
mixed_rc=$?
mixed=$(ls -d "$work"/paper-physics/g1-p4-s8-per-robot-x* 2>/dev/null | head -1)
check "paper --params ROBOT=FILE runs that robot at its physics and reuses the runs already there at it" \
  bash -c "[ $mixed_rc -eq 0 ] && [ \$(grep -c '^reusing $work/paper-physics/g1-p4-s8-960hz-20it/worm5-' '$work/paper-mixed.err') -eq 3 ] && \
           [ \$(grep -c '^running $work/paper-physics/g1-p4-s8/linear7-' '$work/paper-mixed.err') -eq 3 ] && \
           [ -s '$work/paper-physics/g1-p4-s8/linear7.png' ] && [ -s '$work/paper-physics/g1-p4-s8-960hz-20it/worm5-box.png' ]"
check "paper with robots at different physics writes one table over them, with each robot's physics" \
  bash -c "[ -n '$mixed' ] && echo '$mixed' | grep -qE -- '-per-robot-x[0-9a-f]{8}\$' && \
           grep -qF '\`g1-p4-s8-per-robot-x' '$mixed/paper.md' && \
           grep -qE '^- worm5 \(\`g1-p4-s8-960hz-20it\`\): timestep 0.00104167 s, .* 20 solver iterations' '$mixed/paper.md' && \
           grep -qE '^- linear7 \(\`g1-p4-s8\`\): timestep 0.00104167 s, .*engine mujoco newton' '$mixed/paper.md' && \
           [ \$(grep -cE '^\| (worm5|linear7) \| co-evolution against controllers, the paper.s protocol \(equal generations\) \| 1 / 1 \| ' '$mixed/paper.md') -eq 10 ] && \
           grep -qF '](../paper-physics/g1-p4-s8/linear7-box.png)' '$work/doc/MIXED.md' && \
           grep -qF '](../paper-physics/g1-p4-s8-960hz-20it/worm5.png)' '$work/doc/MIXED.md' && \
           [ -z \"\$(ls '$mixed' | grep -v '^paper.md\$')\" ]"
cp "$mixed/paper.md" "$work/mixed.first.md"
check "paper --no-run regenerates the table over robots at different physics byte for byte" \
  bash -c "'$coevo' ${paper_mixed[*]} --no-run >/dev/null 2>&1 && cmp -s '$mixed/paper.md' '$work/mixed.first.md'"
check "paper --no-run counts every run of a robot whose directory is not there yet as missing" \
  bash -c "echo '{\"solverIterations\": 21}' >'$work/iterations21.json' && \
           '$coevo' paper --no-run --seeds 1 --generations 1 --population 4 --steps 8 --robots worm5,quadruped16 \
             --params 'worm5=$work/finer.json' --params 'quadruped16=$work/iterations21.json' --out '$work/paper-physics' >/dev/null 2>&1 && \
           grep -hE '^\| quadruped16 \| controllers \| 1 x 4 = 4 \| 0 of 1 \|' '$work'/paper-physics/g1-p4-s8-per-robot-x*/paper.md | grep -q . && \
           grep -qh '^| no completed run yet |' '$work'/paper-physics/g1-p4-s8-per-robot-x*/paper.md && \
           [ ! -e '$work/paper-physics/g1-p4-s8-480hz-21it' ]"
check "paper --no-run counts what the runs not there yet would take, from the runs that are" \
  bash -c "'$coevo' paper --no-run --seeds 3 --generations 1 --population 4 --steps 8 --robots worm5,linear7 --params 'worm5=$work/finer.json' \
             --out '$work/paper-physics' >/dev/null 2>&1 && \
           grep -qE '^12 runs are not there yet; .* They would make 80 evaluations more: about [0-9.]+ (hours|minutes|seconds) at ' \
             '$mixed/paper.md'"
refuses "paper --params for a robot not among --robots" "--params quadruped16=$work/finer.json: quadruped16 is not among --robots" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "quadruped16=$work/finer.json" --out "$work/paper-bad"
refuses "paper --params twice for one robot" "--params worm5=$work/finer.json: a second file for worm5" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "worm5=$work/finer.json" \
  --params "worm5=$work/finer.json" --out "$work/paper-bad"
refuses "paper --params ROBOT=FILE that does not validate" "--params $work/no_iterations.json: params.solver_iterations" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "worm5=$work/no_iterations.json" --out "$work/paper-bad"
refuses "paper --params ROBOT= with no file" "--params worm5=: no file after" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "worm5=" --out "$work/paper-bad"
refuses "paper --params with two files for every robot" "a second file for every robot" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5 --params "$work/finer.json" --params "$work/finer.json" --out "$work/paper-bad"
refuses "paper --robots with a robot named twice" "--robots: worm5 named twice" \
  paper --seeds 1 --generations 1 --population 4 --robots worm5,linear7,worm5 --out "$work/paper-bad"
refuses "paper --robots with an empty name" "--robots: an empty robot name" \
  paper --seeds 1 --generations 1 --population 4 --robots "" --out "$work/paper-bad"
check "paper --params refused leaves no study directory" bash -c "[ ! -e '$work/paper-bad' ]"
"$coevo" compare --algorithms ga --evaluations 8 --population 4 --seeds 1 --steps 8 --params "$work/finer.json" \
  --out "$work/compare-finer" >/dev/null 2>&1
check "compare --params runs at that physics" \
  bash -c "grep -q '20 solver iterations' '$work/compare-finer/compare.md' && \
           grep -q '\"solver_iterations\": 20' '$work/compare-finer/worm5-ga-seed1/spec.json'"

# coevo physics-check, on a tiny ladder.
cat >"$work/ladder.json" <<'LADDER'
{"rungs": [{"name": "coarse", "params": {"solverIterations": 5}}],
 "reference": {"name": "fine", "params": {"solverIterations": 20}}}
LADDER
echo '{"controlSteps": 8}' >"$work/short_physics.json"
"$coevo" physics-check --robot worm5 --random-pairs 4 --ladder "$work/ladder.json" --base "$work/short_physics.json" \
  --run "$work/run1" --out "$work/physics" >/dev/null 2>&1
check "physics-check writes its tables and plot, with the run's best pair" \
  bash -c "grep -qE '^\| worm5 \| coarse \| bullet_hinge 5it, 480 Hz \| [0-9.]+ \|' '$work/physics/rungs.md' && [ -s '$work/physics/rungs.png' ] && \
           grep -q '^worm5,$work/run1,0,\"coarse\",' '$work/physics/evaluations.csv' && \
           [ \$(grep -c '^worm5,random,' '$work/physics/evaluations.csv') -eq 8 ]"
check "a run's best.json holds the check at the finer physics" \
  bash -c "grep -q '\"check\"' '$work/run1/best.json' && grep -q best_check_distance_cm '$work/run1/summary.json'"
"$coevo" physics-check --robot worm5 --random-pairs 2 --base "$work/short_physics.json" --out "$work/physics-default" \
  >/dev/null 2>"$work/physics-default.err"
check "physics-check's built-in ladder stays in the default engine, MuJoCo, and names it in every row" \
  bash -c "grep -q 'built-in ladder, in the engine of the physics checked, against the reference mujoco newton at 3840 Hz' '$work/physics-default.err' && \
           [ \$(grep -c '^| worm5 |' '$work/physics-default/rungs.md') -eq \$(grep -c '^| worm5 | [^|]* | mujoco newton, [0-9]* Hz |' '$work/physics-default/rungs.md') ] && \
           grep -q '| reference | mujoco newton, 3840 Hz |' '$work/physics-default/rungs.md'"
echo '{"rungs": [{"name": "bad", "params": {"solverIterations": 0}}], "reference": {"name": "r"}}' >"$work/bad_ladder.json"
refuses "a ladder rung with no solver iterations" "ladder.rungs[0] (bad): params.solver_iterations" \
  physics-check --robot worm5 --random-pairs 1 --ladder "$work/bad_ladder.json" --out "$work/physics2"
refuses "physics-check of a directory that holds no run" "not a run directory" physics-check --run "$work" --out "$work/physics3"

# coevo serve checks every flag before it opens the store or listens.
# refuses_to_serve NAME EXPECTED_MESSAGE ARGS...: `coevo serve ARGS` must exit 2 at once with the
# message on stderr, having created no store and listened nowhere (a server that started would
# still be running when timeout stops it: exit 124).
refuses_to_serve() {
  local name=$1 expected=$2; shift 2
  rm -f "$work/serve.db"
  timeout 10 "$coevo" serve "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -eq 2 ] && grep -qF -- "$expected" "$work/err" && ! grep -q listening "$work/err" &&
     [ ! -e "$work/serve.db" ]; then
    echo "ok   serve refuses $name"
  else
    echo "FAIL serve refuses $name: exit $rc, stderr: $(cat "$work/err")"
    failures=$((failures + 1))
  fi
}
at=(--listen 127.0.0.1:0 --db "$work/serve.db")
refuses_to_serve "an empty listen address" "--listen: must not be empty" --listen "" --db "$work/serve.db"
refuses_to_serve "an empty database path" "--db: must not be empty" --listen 127.0.0.1:0 --db ""
refuses_to_serve "negative threads" "--threads: -3 must be >= 0" "${at[@]}" --threads -3
refuses_to_serve "a store no row of --store's table names" '--store: unknown store "nosuch"; expected sqlite' \
  "${at[@]}" --store nosuch
refuses_to_serve "a negative lease" "--lease-s: -5 must be > 0" "${at[@]}" --lease-s -5
refuses_to_serve "a zero lease" "--lease-s: 0 must be > 0" "${at[@]}" --lease-s 0
refuses_to_serve "a NaN lease" "--lease-s: nan is not finite" "${at[@]}" --lease-s nan
refuses_to_serve "an infinite lease" "--lease-s: inf is not finite" "${at[@]}" --lease-s inf
refuses_to_serve "a lease over a week" "--lease-s: 1e+09 must be at most 604800" "${at[@]}" --lease-s 1e9
refuses_to_serve "a lease that is not a number" "--lease-s" "${at[@]}" --lease-s soon
refuses_to_serve "no experiments at once" "--max-experiments: 0 must be >= 1" "${at[@]}" --max-experiments 0
refuses_to_serve "a negative population limit" "--max-population: -1 must be >= 1" "${at[@]}" --max-population -1
refuses_to_serve "a zero control-step limit" "--max-control-steps: 0 must be >= 1" "${at[@]}" --max-control-steps 0
refuses_to_serve "a zero hidden-layer limit" "--max-hidden: 0 must be >= 1" "${at[@]}" --max-hidden 0
refuses_to_serve "a zero message size" "--max-message-bytes: 0 must be >= 1" "${at[@]}" --max-message-bytes 0
refuses_to_serve "a message size over an int" "--max-message-bytes" "${at[@]}" --max-message-bytes 99999999999
refuses_to_serve "several bad flags, naming the first" "--threads: -3 must be >= 0" \
  "${at[@]}" --lease-s -5 --max-experiments 0 --threads -3
# The smallest values allowed start a server, which SIGTERM stops cleanly.
"$coevo" serve "${at[@]}" --threads 0 --lease-s 0.001 --max-experiments 1 --max-population 1 --max-control-steps 1 \
  --max-hidden 1 --max-message-bytes 1 2>"$work/serve.err" &
pid=$!
for _ in $(seq 50); do grep -q listening "$work/serve.err" && break; sleep 0.2; done
kill -TERM $pid; wait $pid; rc=$?
check "serve starts with the smallest values allowed and stops on SIGTERM" \
  bash -c "[ $rc -eq 0 ] && grep -q listening '$work/serve.err' && [ -e '$work/serve.db' ]"

[ $failures -eq 0 ] || { echo "$failures check(s) failed"; exit 1; }
echo "all CLI checks passed"
