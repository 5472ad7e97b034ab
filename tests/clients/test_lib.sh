# What the shell tests of tests/clients share; each sources it after setting `failures=0`.

# check NAME COMMAND...: the command must succeed; prints "ok   NAME" or "FAIL NAME" and counts.
check() {
  local name=$1; shift
  if "$@"; then
    echo "ok   $name"
    passes=$((${passes:-0} + 1))
  else
    echo "FAIL $name"
    failures=$((failures + 1))
  fi
}

# A TCP port on 127.0.0.1 that nothing listens on now.
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# make_pki DIR: the lab's PKI as docs/SERVICE.md makes it, in DIR: ca.crt/ca.key, server.crt/.key
# (localhost, 127.0.0.1) and worker.crt/.key (a client certificate), keys readable by their owner
# only. Its openssl output goes to DIR.log; fails if openssl does.
make_pki() {
  mkdir -p "$1"
  (
    cd "$1" || exit 1
    ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
    openssl req -x509 "${ec[@]}" -keyout ca.key -out ca.crt -days 2 -subj "/CN=coevo lab CA" &&
    openssl req "${ec[@]}" -keyout server.key -out server.csr -subj "/CN=localhost" &&
    printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\n' >san.ext &&
    openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2 -extfile san.ext -out server.crt &&
    openssl req "${ec[@]}" -keyout worker.key -out worker.csr -subj "/CN=worker" &&
    openssl x509 -req -in worker.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2 -out worker.crt &&
    chmod 600 ./*.key
  ) >"$1.log" 2>&1
}

# start_server LOG LISTEN ARGS...: `$coevo serve --listen LISTEN ARGS` in the background, its
# stderr appended to LOG. Returns once it says it listens (once more than LOG said before: a
# restart on the same log), 1 if it has not within 10 s. Sets serve_pid (added to pids too) and
# server, the address it listens on (with LISTEN's port 0, the port it was given).
start_server() {
  local log=$1 listen=$2 before now port _
  shift 2
  before=$(grep -c listening "$log" 2>/dev/null)
  "$coevo" serve --listen "$listen" "$@" 2>>"$log" &
  serve_pid=$!
  pids+=("$serve_pid")
  for _ in $(seq 100); do
    now=$(grep -c listening "$log" 2>/dev/null)
    [ "${now:-0}" -gt "${before:-0}" ] && break
    sleep 0.1
  done
  port=$(grep listening "$log" 2>/dev/null | tail -1 | sed -n 's/.*listening on port \([0-9]*\).*/\1/p')
  [ "${now:-0}" -gt "${before:-0}" ] && [ -n "$port" ] || return 1
  server=${listen%:*}:$port
}
