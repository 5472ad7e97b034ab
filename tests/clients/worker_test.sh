#!/usr/bin/env bash
# Usage: worker_test.sh PATH_TO_COEVO. Elastic workers (coevo worker) against a live coevo serve:
# two workers drive an experiment while one of them and the server are killed with SIGKILL; the
# server restarts on its store and the surviving worker, retrying, completes the experiment with
# the history of a server-driven run of the same spec.
set -u
coevo=$1
work=$(mktemp -d)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null; rm -rf "$work"' EXIT
failures=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port, start_server

port=$(free_port)
server=127.0.0.1:$port
serve() {  # a server on $port over $work/serve.db, pairs leased for 2 s (the same address when restarted)
  start_server "$work/serve.err" "127.0.0.1:$port" --db "$work/serve.db" --threads 1 --lease-s 2
}
generation() { "$coevo" status "$1" --server "$server" 2>/dev/null | sed -n 's/.* gen *\([0-9]*\)[/ ].*/\1/p'; }

cat >"$work/spec.json" <<'SPEC'
{"robot": "worm5", "generations": 4, "seed": 4, "configurationGa": {"populationSize": 6},
 "controllerGa": {"populationSize": 6}, "physics": {"controlSteps": 40}}
SPEC
serve || { echo "FAIL the server did not start"; cat "$work/serve.err"; exit 1; }
id=$("$coevo" submit "$work/spec.json" --no-run --server "$server")
check "submit --no-run creates the experiment without running it" \
  bash -c "'$coevo' status '$id' --server '$server' | grep -q CREATED"

worker=(worker --server "$server" --experiment "$id" --threads 1 --batch 2 --max-backoff-s 0.2)
"$coevo" "${worker[@]}" --key a 2>"$work/a.err" &
a=$!
"$coevo" "${worker[@]}" --key b 2>"$work/b.err" &
b=$!
pids+=("$a" "$b")
for _ in $(seq 300); do [ "$(generation "$id")" -ge 1 ] 2>/dev/null && break; sleep 0.1; done
kill -9 "$b"            # a worker dies holding pairs: they come back when its lease runs out
kill -9 "$serve_pid"    # and the server dies: worker a retries until it is back
wait "$serve_pid" "$b" 2>/dev/null
for _ in $(seq 300); do grep -q "retrying in" "$work/a.err" && break; sleep 0.1; done
serve || { echo "FAIL the server did not restart"; cat "$work/serve.err"; exit 1; }
timeout 240 bash -c "wait $a" 2>/dev/null; wait "$a"; rc=$?
check "the surviving worker ends once the experiment has (exit 0)" [ "$rc" -eq 0 ]
check "it retried while the server was down" grep -q "retrying in" "$work/a.err"
check "it reports what it evaluated" grep -q "coevo worker: [0-9]* evaluations" "$work/a.err"
"$coevo" status "$id" --history --server "$server" >"$work/workers.json"
check "the experiment completed" grep -q '"COMPLETED"' "$work/workers.json"

"$coevo" best "$id" --server "$server" >"$work/told.json"
"$coevo" best "$id" --check --server "$server" >"$work/checked.json" 2>"$work/checked.err"
check "best --check re-simulates the workers' best pair here: its whole evaluation, the check physics, no warning" \
  bash -c "grep -q '\"module_count\": 0' '$work/told.json' && grep -q '\"module_count\": 5' '$work/checked.json' && \
           grep -q '\"kept_fraction\"' '$work/checked.json' && grep -q '\"check\"' '$work/checked.json' && \
           [ ! -s '$work/checked.err' ] && \
           [ \"\$(grep -m1 '\"distance_cm\"' '$work/told.json')\" = \"\$(grep -m1 '\"distance_cm\"' '$work/checked.json')\" ]"
driven=$("$coevo" submit "$work/spec.json" --server "$server" --watch | tail -1)
"$coevo" status "$driven" --history --server "$server" >"$work/driven.json"
check "its history is that of a server-driven run of the same spec" \
  cmp -s <(grep -v '"id"\|"created_unix_s"' "$work/workers.json") <(grep -v '"id"\|"created_unix_s"' "$work/driven.json")

"$coevo" worker --server "$server" --experiment exp-nope --threads 1 2>"$work/err"; rc=$?
check "a worker for an experiment the server does not have is refused (exit 2), naming it" \
  bash -c "[ $rc -eq 2 ] && grep -q 'exp-nope' '$work/err'"
"$coevo" worker --server 127.0.0.1:1 --experiment "$id" --give-up-s 1 --max-backoff-s 0.2 2>"$work/err"; rc=$?
check "a worker gives up after --give-up-s of an unreachable server" \
  bash -c "[ $rc -eq 1 ] && grep -q 'has been unreachable for' '$work/err'"
"$coevo" worker --threads -1 2>"$work/err"; rc=$?
check "a negative --threads is refused, naming the flag" \
  bash -c "[ $rc -eq 2 ] && grep -qF -- '--threads: -1 must be >= 0' '$work/err'"
"$coevo" worker --timeout-s 0 2>"$work/err"; rc=$?
check "a zero --timeout-s is refused, naming the flag" \
  bash -c "[ $rc -eq 2 ] && grep -qF -- '--timeout-s: 0 must be finite and > 0' '$work/err'"

# Without --experiment a worker serves whatever is created, until stopped.
"$coevo" worker --server "$server" --threads 1 --quiet 2>"$work/any.err" &
any=$!
pids+=("$any")
third=$("$coevo" submit "$work/spec.json" --no-run --server "$server")
for _ in $(seq 600); do "$coevo" status "$third" --server "$server" | grep -q COMPLETED && break; sleep 0.1; done
kill -TERM "$any"; wait "$any"; rc=$?
check "a worker without --experiment completes a newly created one and stops on SIGTERM (exit 0)" \
  bash -c "[ $rc -eq 0 ] && '$coevo' status '$third' --server '$server' | grep -q COMPLETED && \
           grep -q 'stopped by signal 15' '$work/any.err'"

kill -TERM "$serve_pid"; wait "$serve_pid"
echo "$failures failed"
[ "$failures" -eq 0 ]
