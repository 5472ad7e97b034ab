#!/usr/bin/env bash
# Usage: viz_test.sh PATH_TO_COEVO VIZ_DIR. `coevo replay`, `report` and `snapshot` as a user runs
# them, their bad input, then the pages in headless Chromium (viz_browser_test.mjs).
set -u
coevo=$1
viz=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
passes=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port

# refuses NAME EXPECTED_MESSAGE OUT ARGS...: coevo must exit 2 with the message on stderr, and
# leave nothing at OUT.
refuses() {
  local name=$1 expected=$2 out=$3; shift 3
  "$coevo" "$@" >"$work/stdout" 2>"$work/err"
  local rc=$?
  if [ $rc -eq 2 ] && grep -qF -- "$expected" "$work/err" && [ ! -e "$out" ] && [ "$(wc -l <"$work/err")" -eq 1 ]; then
    echo "ok   refuses $name"
    passes=$((passes + 1))
  else
    echo "FAIL refuses $name: exit $rc, stderr: $(cat "$work/err")$([ -e "$out" ] && echo " ($out was written)")"
    failures=$((failures + 1))
  fi
}

for tool in node chromium; do
  command -v "$tool" >/dev/null || { echo "FAIL $tool is not installed (scripts/setup.sh installs it)"; exit 1; }
done
[ -d "$viz/node_modules/playwright-core" ] || { echo "FAIL $viz/node_modules is missing: run npm ci there (scripts/setup.sh does)"; exit 1; }

# Pair 1 of seed 5 moves 1.4 cm in 30 steps (the default physics), so that its replay shows motion.
"$coevo" evaluate --robot worm5 --count 2 --seed 5 --steps 30 --threads 1 --trajectory "$work/t.jsonl" >/dev/null
"$coevo" run --robot worm5 --generations 2 --population 4 --steps 30 --threads 1 --quiet --out "$work/run" >/dev/null

check "replay writes a page from a trajectory file" \
  bash -c "'$coevo' replay --trajectory '$work/t.jsonl' --index 1 --out '$work/replay.html' >/dev/null"
check "the page is self-contained: three.js inlined, no URL fetched" \
  bash -c "grep -q 'Three.js Authors' '$work/replay.html' && ! grep -qE '(src|href)=\"(https?:)?//' '$work/replay.html'"
check "replay of a run directory defaults to RUN_DIR/replay.html" \
  bash -c "'$coevo' replay --run '$work/run' >/dev/null && [ -s '$work/run/replay.html' ]"
check "report writes RUN_DIR/report.html, with pictures before and after the motion sequence" \
  bash -c "'$coevo' report '$work/run' --pictures >/dev/null && [ \$(grep -o 'src=\"data:image/png;base64,' '$work/run/report.html' | wc -l) -eq 3 ]"
check "report names the best pair's distance from best.json" \
  bash -c "python3 -c \"
import json; d = json.load(open('$work/run/best.json'))['evaluation']['distance_cm']
assert ('%.3f cm' % d) in open('$work/run/report.html').read()\""
check "snapshot renders a PNG at the start and at the end" \
  bash -c "'$coevo' snapshot --trajectory '$work/t.jsonl' --step start --size 640x480 --out '$work/start.png' >/dev/null &&
           '$coevo' snapshot --run '$work/run' --size 640x480 --out '$work/end.png' >/dev/null &&
           python3 -c \"
import struct, sys
for f in ['$work/start.png', '$work/end.png']:
    b = open(f, 'rb').read()
    assert b[:8] == b'\\x89PNG\\r\\n\\x1a\\n', f
    assert struct.unpack('>II', b[16:24]) == (640, 480), f
    assert len(b) > 15000, (f, len(b))  # a blank picture compresses to a few kB
\""
mkdir -p "$work/shared"
check "pages written with --shared-three share one coevo-three.js and stay small" \
  bash -c "'$coevo' replay --trajectory '$work/t.jsonl' --index 0 --shared-three --out '$work/shared/a.html' >/dev/null &&
           '$coevo' replay --trajectory '$work/t.jsonl' --index 1 --shared-three --out '$work/shared/b.html' >/dev/null &&
           '$coevo' report '$work/run' --shared-three --out '$work/shared/report.html' >/dev/null &&
           [ \$(ls '$work/shared' | wc -l) -eq 4 ] && grep -q 'Three.js Authors' '$work/shared/coevo-three.js' &&
           [ \$(stat -c %s '$work/shared/a.html') -lt 200000 ] && [ \$(stat -c %s '$work/shared/report.html') -lt 200000 ] &&
           ! grep -q 'Three.js Authors' '$work/shared/a.html'"

# Bad input: one message naming the file or value, exit 2, nothing written.
refuses "a missing trajectory file" "$work/none.jsonl" "$work/x.html" replay --trajectory "$work/none.jsonl" --out "$work/x.html"
head -c 5000 "$work/t.jsonl" >"$work/cut.jsonl"
refuses "a truncated trajectory file" "$work/cut.jsonl line 1: not a valid coevo.v1.Trajectory in JSON" "$work/x.html" replay --trajectory "$work/cut.jsonl" --out "$work/x.html"
: >"$work/empty.jsonl"
refuses "an empty trajectory file" "$work/empty.jsonl: holds no trajectory" "$work/x.html" replay --trajectory "$work/empty.jsonl" --out "$work/x.html"
refuses "an index past the file" "--index 2: $work/t.jsonl has 2 trajectories" "$work/x.html" replay --trajectory "$work/t.jsonl" --index 2 --out "$work/x.html"
mkdir -p "$work/noresults"
refuses "a run directory without results (replay)" "$work/noresults: not a run directory with results" "$work/x.html" replay --run "$work/noresults" --out "$work/x.html"
refuses "a run directory without results (report)" "$work/noresults: not a run directory with results" "$work/noresults/report.html" report "$work/noresults"
refuses "a step out of range" "--step 31: out of range, the trajectory has steps 0..30" "$work/x.png" snapshot --trajectory "$work/t.jsonl" --step 31 --out "$work/x.png"
refuses "a step that is not a number" "--step last: not a step" "$work/x.png" snapshot --trajectory "$work/t.jsonl" --step last --out "$work/x.png"
refuses "--step before without a run" "--step before: needs --run DIR" "$work/x.png" snapshot --trajectory "$work/t.jsonl" --step before --out "$work/x.png"
refuses "both a trajectory and a run" "give one" "$work/x.html" replay --trajectory "$work/t.jsonl" --run "$work/run" --out "$work/x.html"

echo "$passes passed, $failures failed (command line)"
echo "--- in the browser"
node "$here/viz_browser_test.mjs" "$viz" "$work/replay.html" "$work/run/report.html" "$work/shared/b.html" || failures=$((failures + 1))
[ $failures -eq 0 ]
