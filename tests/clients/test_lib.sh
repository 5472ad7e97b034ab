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
