#!/usr/bin/env bash
# Usage: dashboard_test.sh PATH_TO_COEVO VIZ_DIR [SHOTS_DIR]. coevo dashboard against a real
# coevo serve (a running experiment, two completed ones of one set-up) and real run directories
# (one finished, one that coevo run is still writing, a study directory), then its pages in
# headless Chromium (dashboard_browser_test.mjs). With SHOTS_DIR, the pages' screenshots are
# saved there (docs/VIEWING.md's: `bash tests/clients/dashboard_test.sh build/clients/cli/coevo
# clients/viz docs/images`).
set -u
coevo=$1
viz=$2
shots=${3:-}
work=$(mktemp -d)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null; rm -rf "$work"' EXIT
failures=0
. "$(dirname "$0")/test_lib.sh"  # check, free_port, start_server
for tool in node chromium python3; do
  command -v "$tool" >/dev/null || { echo "FAIL $tool is missing (scripts/setup.sh installs it)"; exit 1; }
done
[ -d "$viz/node_modules/playwright-core" ] || { echo "FAIL $viz/node_modules is missing: run npm ci there"; exit 1; }

spec() {  # spec GENERATIONS SEED NAME
  cat <<SPEC
{"name": "$3", "robot": "worm5", "generations": $1, "seed": $2, "configurationGa": {"populationSize": 6},
 "controllerGa": {"populationSize": 6}, "physics": {"controlSteps": 20}}
SPEC
}
spec 4000 11 long-worm >"$work/long.json"
spec 6 21 small-worm-seed21 >"$work/small.json"
spec 6 22 small-worm-seed22 >"$work/other.json"

start_server "$work/serve.err" "127.0.0.1:$(free_port)" --db "$work/serve.db" --threads 1 ||
  { echo "FAIL the server did not start"; cat "$work/serve.err"; exit 1; }
done_id=$("$coevo" submit "$work/small.json" --server "$server" --watch | tail -1)
other_id=$("$coevo" submit "$work/other.json" --server "$server" --watch | tail -1)
running_id=$("$coevo" submit "$work/long.json" --server "$server")
check "the experiments were created" test -n "$done_id" -a -n "$other_id" -a -n "$running_id"

mkdir -p "$work/runs/study"
"$coevo" run --spec "$work/small.json" --out "$work/runs/study/finished" --threads 1 >/dev/null 2>&1
check "a finished run directory" test -f "$work/runs/study/finished/summary.json"
"$coevo" plot "$work/runs/study/finished" --out "$work/runs/study/finished.png" >/dev/null 2>&1
printf '# A study\n\n| arm | best |\n|---|---|\n| finished | see the run |\n' >"$work/runs/study/paper.md"
"$coevo" run --spec "$work/long.json" --out "$work/runs/live" --threads 1 >/dev/null 2>&1 &
pids+=("$!")
for _ in $(seq 100); do [ -f "$work/runs/live/history.csv" ] && break; sleep 0.1; done

"$coevo" dashboard --server "$server" --runs "$work/runs" --listen 127.0.0.1:0 2>"$work/dashboard.err" &
pids+=("$!")
for _ in $(seq 100); do grep -q "coevo dashboard: http" "$work/dashboard.err" && break; sleep 0.1; done
url=$(sed -n 's|.*coevo dashboard: \(http://[^/]*\)/.*|\1|p' "$work/dashboard.err")
check "the dashboard starts on loopback and says where" test -n "$url"
check "it says it is read-only" grep -q "read-only" "$work/dashboard.err"

check "a dashboard off loopback without TLS is refused, naming --listen" \
  bash -c "'$coevo' dashboard --runs '$work/runs' --listen 0.0.0.0:0 2>&1 | grep -q -- '--listen 0.0.0.0:0: plain HTTP is served on a loopback address only'"
check "a dashboard with nothing to show is refused" \
  bash -c "'$coevo' dashboard 2>&1 | grep -q -- '--server or --runs'"
check "a --runs that is not a directory is refused, naming it" \
  bash -c "'$coevo' dashboard --runs '$work/nope' --listen 127.0.0.1:0 2>&1 | grep -q -- '--runs $work/nope: not a directory'"

# HTTPS: off loopback with a certificate and its key (a CA of the test's own, as docs/SERVICE.md
# makes one), and a key that others may read is refused.
pki=$work/pki
make_pki "$pki" || { echo "FAIL openssl could not make the certificates"; cat "$pki.log"; exit 1; }
"$coevo" dashboard --runs "$work/runs" --listen 0.0.0.0:0 --tls-cert "$pki/server.crt" --tls-key "$pki/server.key" \
  2>"$work/https.err" &
pids+=("$!")
for _ in $(seq 100); do grep -q "coevo dashboard: https" "$work/https.err" && break; sleep 0.1; done
https_port=$(sed -n 's|.*coevo dashboard: https://[^:]*:\([0-9]*\)/.*|\1|p' "$work/https.err")
https_get() {  # https_get PATH: the body, over TLS trusting the test's CA
  python3 - "$https_port" "$1" "$pki/ca.crt" <<'PY'
import ssl, sys, urllib.request
port, path, ca = sys.argv[1:]
context = ssl.create_default_context(cafile=ca)
print(urllib.request.urlopen(f"https://localhost:{port}{path}", context=context, timeout=20).read().decode())
PY
}
check "off loopback it serves HTTPS with --tls-cert and --tls-key" \
  bash -c "$(declare -f https_get); https_port=$https_port pki=$pki https_get '/api/experiments' | grep -q 'run:live'"
check "and plain HTTP there gets no page" \
  bash -c "! python3 -c \"import urllib.request; urllib.request.urlopen('http://127.0.0.1:$https_port/', timeout=5)\" 2>/dev/null"
cp "$pki/server.key" "$work/open.key" && chmod 644 "$work/open.key"
check "a key file that others may read is refused, naming --tls-key" \
  bash -c "'$coevo' dashboard --runs '$work/runs' --listen 0.0.0.0:0 --tls-cert '$pki/server.crt' --tls-key '$work/open.key' 2>&1 | grep -q -- '--tls-key'"

[ -n "$shots" ] && mkdir -p "$shots"
node "$(dirname "$0")/dashboard_browser_test.mjs" "$viz" "$url" "$running_id" "$done_id" "$other_id" "run:live" \
  "$serve_pid" ${shots:+"$shots"} || failures=$((failures + 1))

[ "$failures" -eq 0 ] && echo "dashboard: all checks passed" || echo "dashboard: $failures failed"
exit $((failures > 0))
