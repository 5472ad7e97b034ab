#!/usr/bin/env bash
# Usage: security_test.sh PATH_TO_COEVO PATH_TO_COEVO_NLOPT_POPULATION. `coevo serve` with TLS and
# tokens as a user runs it (docs/SERVICE.md, "Security"): a throwaway CA and certificates made with
# openssl, the flags' refusals, clients with and without the CA, tokens and client certificates,
# owners, workers acting for an owner, and the C++ embedding example over TLS with a token.
set -u
coevo=$1
nlopt_population=$2
work=$(mktemp -d)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null; rm -rf "$work"' EXIT
failures=0

. "$(dirname "$0")/test_lib.sh"  # check, free_port, make_pki, start_server
# fails NAME EXIT EXPECTED COMMAND...: the command must exit EXIT with EXPECTED on stderr.
fails() {
  local name=$1 want=$2 expected=$3; shift 3
  "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -eq "$want" ] && grep -qF -- "$expected" "$work/err"; then
    echo "ok   $name"
  else
    echo "FAIL $name: exit $rc, stderr: $(cat "$work/err")"
    failures=$((failures + 1))
  fi
}

# The lab's PKI, as docs/SERVICE.md makes it.
pki=$work/pki
make_pki "$pki" || { echo "FAIL openssl could not make the certificates"; cat "$pki.log"; exit 1; }
printf '# NAME TOKEN\nalice %s\nbob %s\n' "$(openssl rand -hex 16)" "$(openssl rand -hex 16)" >"$work/tokens"
chmod 600 "$work/tokens"
awk '/^alice/ {print $2}' "$work/tokens" >"$work/alice.token"
awk '/^bob/ {print $2}' "$work/tokens" >"$work/bob.token"

# Refused at start, exit 2, before the store is made.
refuses_to_serve() {  # NAME EXPECTED ARGS...
  local name=$1 expected=$2; shift 2
  rm -f "$work/serve.db"
  timeout 10 "$coevo" serve --db "$work/serve.db" "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -eq 2 ] && grep -qF -- "$expected" "$work/err" && [ ! -e "$work/serve.db" ]; then
    echo "ok   serve refuses $name"
  else
    echo "FAIL serve refuses $name: exit $rc, stderr: $(cat "$work/err")"
    failures=$((failures + 1))
  fi
}
tls=(--tls-cert "$pki/server.crt" --tls-key "$pki/server.key")
refuses_to_serve "plaintext on every interface" "--listen 0.0.0.0:0: plaintext is served on a loopback address only" \
  --listen 0.0.0.0:0
refuses_to_serve "plaintext on a network address" "give --tls-cert and --tls-key" --listen 192.0.2.7:0
refuses_to_serve "a key that is not the certificate's" "--tls-key $pki/worker.key: does not match the certificate" \
  --listen 127.0.0.1:0 --tls-cert "$pki/server.crt" --tls-key "$pki/worker.key"
refuses_to_serve "a certificate it cannot read" "--tls-cert $pki/none.crt: cannot read" \
  --listen 127.0.0.1:0 --tls-cert "$pki/none.crt" --tls-key "$pki/server.key"
refuses_to_serve "a certificate without its key" "--tls-key: needed with --tls-cert" \
  --listen 0.0.0.0:0 --tls-cert "$pki/server.crt"
refuses_to_serve "a token file it cannot read" "--tokens $work/none: cannot read" --listen 127.0.0.1:0 --tokens "$work/none"
cp "$work/tokens" "$work/loose"; chmod 644 "$work/loose"
refuses_to_serve "a token file that others may read" "--tokens $work/loose: others may read or write it" \
  --listen 127.0.0.1:0 --tokens "$work/loose"
bad_tokens() {  # NAME EXPECTED LINES
  printf '%b' "$3" >"$work/bad"; chmod 600 "$work/bad"
  refuses_to_serve "$1" "$2" --listen 127.0.0.1:0 --tokens "$work/bad"
}
bad_tokens "a short token, naming the file and line" "--tokens $work/bad:2: the token of bob has 5 characters" \
  "alice 0123456789abcdef\nbob 12345\n"
bad_tokens "a name given twice" "--tokens $work/bad:3: name alice already has a token (line 1)" \
  "alice 0123456789abcdef\n\nalice fedcba9876543210\n"
bad_tokens "a token given twice" "--tokens $work/bad:2: the token of bob is the token of line 1" \
  "alice 0123456789abcdef\nbob 0123456789abcdef\n"
bad_tokens "a line that is not NAME TOKEN" "--tokens $work/bad:1: 1 fields" "0123456789abcdef\n"
bad_tokens "a file without tokens" "holds no token" "# nobody\n"

# A server for the network: TLS and tokens (on 127.0.0.1 here, as a test must).
serve() {  # serve LOG ARGS...: starts coevo serve on a port of its own and sets $server
  local log=$1; shift
  start_server "$work/$log.err" 127.0.0.1:0 --db "$work/$log.db" --threads 1 "$@"
}
serve secure "${tls[@]}" --tokens "$work/tokens"
check "the server says it serves TLS and wants tokens" grep -q "TLS, tokens required" "$work/secure.err"
alice=(--server "$server" --tls-ca "$pki/ca.crt" --token-file "$work/alice.token")
bob=(--server "$server" --tls-ca "$pki/ca.crt" --token-file "$work/bob.token")

cat >"$work/spec.json" <<'SPEC'
{"robot": "worm5", "generations": 2, "seed": 4, "configurationGa": {"populationSize": 4},
 "controllerGa": {"populationSize": 4}, "physics": {"controlSteps": 20}}
SPEC
id=$("$coevo" submit "$work/spec.json" --no-run "${alice[@]}")
check "alice's experiment gets a random id (exp- and 24 hex digits)" bash -c "[[ '$id' =~ ^exp-[0-9a-f]{24}$ ]]"
check "its status names its owner" bash -c "'$coevo' status '$id' ${bob[*]} | grep -q 'CREATED .*owner alice'"
check "\$COEVO_TOKEN_FILE stands for --token-file" \
  bash -c "COEVO_TOKEN_FILE='$work/bob.token' '$coevo' status --server '$server' --tls-ca '$pki/ca.crt' | grep -q '$id'"

fails "a client without a token is unauthenticated" 1 "authorization: no token" \
  "$coevo" status --server "$server" --tls-ca "$pki/ca.crt"
echo "not-a-token-of-this-server" >"$work/wrong.token"
fails "a client with a wrong token is unauthenticated" 1 "authorization: the token is none of this server's" \
  "$coevo" status --server "$server" --tls-ca "$pki/ca.crt" --token-file "$work/wrong.token"
fails "a client that does not trust the server's CA is told what to give" 1 "give the CA that signed it, --tls-ca" \
  "$coevo" status --server "$server" --tls --token-file "$work/alice.token"
fails "a plaintext client of a TLS server is told to use TLS" 1 "connect with --tls-ca" \
  "$coevo" status --server "$server" --token-file "$work/alice.token"
fails "a CA file without a certificate is refused, naming the flag" 2 "--tls-ca $pki/ca.key: holds no PEM certificate" \
  "$coevo" status --server "$server" --tls-ca "$pki/ca.key"
fails "bob may not cancel alice's experiment" 1 "experiment_id: experiment $id is owned by alice: only its owner may cancel it" \
  "$coevo" cancel "$id" "${bob[@]}"
fails "nor delete it" 1 "only its owner may delete it" "$coevo" delete "$id" "${bob[@]}"
fails "nor work on it with his token" 1 "only its owner may ask for its pairs" \
  "$coevo" worker --experiment "$id" --threads 1 "${bob[@]}"

# Bob's worker, serving whatever there is: it completes bob's experiment and leaves alice's.
his=$("$coevo" submit "$work/spec.json" --no-run "${bob[@]}")
"$coevo" worker --threads 1 --max-backoff-s 0.2 "${bob[@]}" 2>"$work/bob-worker.err" &
pids+=($!)
bob_worker=$!
for _ in $(seq 600); do "$coevo" status "$his" "${bob[@]}" | grep -q COMPLETED && break; sleep 0.1; done
kill -TERM "$bob_worker"; wait "$bob_worker"; rc=$?
check "bob's worker completes bob's experiment and leaves alice's" \
  bash -c "[ $rc -eq 0 ] && '$coevo' status '$his' ${bob[*]} | grep -q COMPLETED &&
           '$coevo' status '$id' ${bob[*]} | grep -q CREATED && grep -q 'owned by alice' '$work/bob-worker.err'"

# Alice's worker, over TLS with her token, completes hers.
"$coevo" worker --experiment "$id" --threads 1 "${alice[@]}" 2>"$work/alice-worker.err"; rc=$?
check "alice's worker completes alice's experiment" \
  bash -c "[ $rc -eq 0 ] && '$coevo' status '$id' ${bob[*]} | grep -q COMPLETED"
"$coevo" status "$id" --history "${alice[@]}" >"$work/alice.json"
"$coevo" status "$his" --history "${bob[@]}" >"$work/bob.json"
check "both have the history of the same spec, whoever owns them and whatever their ids" \
  cmp -s <(grep -v '"id"\|"owner"\|"created_unix_s"' "$work/alice.json") <(grep -v '"id"\|"owner"\|"created_unix_s"' "$work/bob.json")
check "alice may delete hers" bash -c "'$coevo' delete '$id' ${alice[*]} | grep -q 'deleted $id'"
fails "after which it is gone" 2 "experiment_id: no experiment" "$coevo" status "$id" "${alice[@]}"

# The embedding example (a client's own optimizer, docs/EMBEDDING.md) takes the same client flags.
example=(--generations 2 --population 3 --steps 10 --seed 2)
check "the C++ example completes its experiment over TLS with alice's token" \
  "$nlopt_population" "${alice[@]}" "${example[@]}"
fails "and is unauthenticated without a token" 1 "authorization: no token" \
  "$nlopt_population" --server "$server" --tls-ca "$pki/ca.crt" "${example[@]}"
fails "and names the flag of a file it cannot read" 2 "--token-file $work/none: cannot read" \
  "$nlopt_population" --server "$server" --tls-ca "$pki/ca.crt" --token-file "$work/none" "${example[@]}"
kill -TERM "$serve_pid"; wait "$serve_pid"

# Mutual TLS: only clients with a certificate of the CA.
serve mtls "${tls[@]}" --tls-client-ca "$pki/ca.crt"
check "the server says it asks for client certificates" grep -q "TLS with client certificates" "$work/mtls.err"
fails "a client without a certificate is refused, told to show one" 1 "if it asks for client certificates, connect with --tls-cert and --tls-key" "$coevo" status --server "$server" --tls-ca "$pki/ca.crt"
check "a client with one is served" \
  "$coevo" status --server "$server" --tls-ca "$pki/ca.crt" --tls-cert "$pki/worker.crt" --tls-key "$pki/worker.key"
fails "a client certificate without its key is refused, naming the flag" 2 "--tls-key: needed with --tls-cert" \
  "$coevo" status --server "$server" --tls-ca "$pki/ca.crt" --tls-cert "$pki/worker.crt"
kill -TERM "$serve_pid"; wait "$serve_pid"

echo "$failures failed"
[ "$failures" -eq 0 ]
