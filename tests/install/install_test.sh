#!/usr/bin/env bash
# Usage: install_test.sh BUILD_DIR CONSUMER_SOURCE_DIR CXX_COMPILER [FLAGS]. Installs coevo from BUILD_DIR
# into a fresh prefix, builds a separate project against it (find_package(coevo CONFIG)), and runs
# its two programs: an in-process ask/tell loop on worm5, and the same spec through the installed
# coevo serve with coevo::client. Both must complete, with the same best distance. FLAGS (the
# sanitizer flags of a sanitizer build, which its libraries need at link time) go to the consumer's
# compiler and linker.
set -u
build=$1 consumer=$2 cxx=$3 flags=${4:-}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
failures=0
check() {  # check NAME COMMAND...: the command must succeed
  local name=$1; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; failures=$((failures + 1)); fi
}

prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1
check "cmake --install installs the package, the headers, the protos and the CLI" \
  bash -c "[ -f '$prefix/lib/cmake/coevo/coevoConfig.cmake' ] && [ -f '$prefix/lib/cmake/coevo/coevoConfigVersion.cmake' ] &&
           [ -f '$prefix/include/coevo/api/experiments/local_run.h' ] && [ -f '$prefix/include/coevo/coevo/v1/service.pb.h' ] &&
           [ -f '$prefix/share/coevo/proto/coevo/v1/service.proto' ] && [ -x '$prefix/bin/coevo' ]"
cmake -S "$consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >"$work/configure.log" 2>&1 &&
  cmake --build "$work/consumer" >"$work/build.log" 2>&1
rc=$?
check "a project builds against the installed prefix with find_package(coevo CONFIG REQUIRED)" [ $rc -eq 0 ]
[ $rc -eq 0 ] || { tail -30 "$work/configure.log" "$work/build.log"; exit 1; }

"$work/consumer/in_process" >"$work/in_process.out" 2>&1
check "its in-process ask/tell loop on worm5 completes" grep -q "in_process: 16 evaluations, best" "$work/in_process.out"

"$prefix/bin/coevo" serve --listen 127.0.0.1:0 --db "$work/serve.db" --threads 1 2>"$work/serve.err" &
for _ in $(seq 100); do grep -q listening "$work/serve.err" && break; sleep 0.1; done
port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/serve.err")
"$work/consumer/through_server" "127.0.0.1:$port" >"$work/through_server.out" 2>&1
check "its loop through the installed coevo serve with coevo::client completes" \
  grep -q "through_server: COMPLETED, 16 evaluations, best" "$work/through_server.out"
best() { sed -n 's/.*best \([0-9.]*\) cm.*/\1/p' "$1"; }
check "both find the same best pair (same spec, same seed)" \
  bash -c "[ -n '$(best "$work/in_process.out")' ] && [ '$(best "$work/in_process.out")' = '$(best "$work/through_server.out")' ]"
cat "$work/in_process.out" "$work/through_server.out"
echo "$failures failed"
[ "$failures" -eq 0 ]
