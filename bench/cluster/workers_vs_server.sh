#!/usr/bin/env bash
# Usage: workers_vs_server.sh PATH_TO_COEVO [ROBOT] [GENERATIONS] [POPULATION] [WORKERS]
# Evaluations per second of one experiment driven by the server itself (coevo submit, the
# server's threads = WORKERS) against the same experiment driven by WORKERS coevo worker
# processes of one thread each, on one machine; prints a markdown row per mode and the ratio.
set -eu
coevo=$1 robot=${2:-spider17} generations=${3:-2} population=${4:-8} workers=${5:-2}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
cat >"$work/spec.json" <<SPEC
{"robot": "$robot", "generations": $generations, "seed": 3, "configurationGa": {"populationSize": $population},
 "controllerGa": {"populationSize": $population}}
SPEC
"$coevo" serve --listen 127.0.0.1:0 --db "$work/s.db" --threads "$workers" 2>"$work/serve.err" &
for _ in $(seq 100); do grep -q listening "$work/serve.err" && break; sleep 0.1; done
server=127.0.0.1:$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/serve.err")
evaluations() { "$coevo" status "$1" --server "$server" | sed -n 's/.* evals *\([0-9]*\) .*/\1/p'; }

start=$(date +%s.%N)
driven=$("$coevo" submit "$work/spec.json" --server "$server" --watch | tail -1)
driven_s=$(python3 -c "print($(date +%s.%N) - $start)")

id=$("$coevo" submit "$work/spec.json" --no-run --server "$server")
start=$(date +%s.%N)
for k in $(seq "$workers"); do
  "$coevo" worker --server "$server" --experiment "$id" --threads 1 --quiet --key "w$k" 2>"$work/w$k.err" &
done
wait $(jobs -p | tail -n "$workers")
workers_s=$(python3 -c "print($(date +%s.%N) - $start)")
n=$(evaluations "$id")
[ "$n" = "$(evaluations "$driven")" ] || { echo "evaluation counts differ" >&2; exit 1; }
"$coevo" status "$id" --history --server "$server" | grep -v '"id"' >"$work/a"
"$coevo" status "$driven" --history --server "$server" | grep -v '"id"' >"$work/b"
cmp -s "$work/a" "$work/b" && same=yes || same=no
echo "| mode | $robot evaluations | wall | evaluations/s |"
echo "|---|---:|---:|---:|"
printf '| server-driven, %d threads | %d | %.1f s | %.2f |\n' "$workers" "$n" "$driven_s" "$(python3 -c "print($n / $driven_s)")"
printf '| %d workers of 1 thread | %d | %.1f s | %.2f |\n' "$workers" "$n" "$workers_s" "$(python3 -c "print($n / $workers_s)")"
printf 'workers / server-driven throughput: %.3f; same history: %s\n' "$(python3 -c "print($driven_s / $workers_s)")" "$same"
