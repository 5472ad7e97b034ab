#!/usr/bin/env bash
# Installs what coevo needs from Debian 12's packages (only what is missing) and builds it.
# Usage: scripts/setup.sh [extra cmake arguments]. Run as root on a fresh machine, or as a user
# who already has the packages.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  ccache  # what was compiled before (a rerun of .ci/run on one machine, a branch switched back) is a lookup
  clang  # the thread-safety check of api/'s locks (ctest api_thread_safety); the build itself is GCC's
  libclang-rt-14-dev  # clang's sanitizer and libFuzzer runtimes (scripts/sanitize.sh)
  libbullet-dev libmujoco-dev libeigen3-dev libtbb-dev libnlopt-dev libnlopt-cxx-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc libabsl-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libsqlite3-dev libopenmpi-dev openmpi-bin
  libcpp-httplib-dev  # coevo dashboard's web server
  libssl-dev openssl  # the server's TLS files and tokens (libcrypto); certificates made by the tests
  python3 gnuplot-nox
  python3-grpcio python3-protobuf python3-numpy python3-pytest python3-optuna
  python3-venv python3-pip python3-setuptools python3-wheel python3-mypy
  chromium nodejs ca-certificates
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Debian's npm, unless the nodejs at hand brings its own.
command -v npm >/dev/null || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "coevo setup: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "coevo setup: these packages are missing and installing them needs root" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The browser pieces (clients/viz): three.js, inlined into the replay pages at build time, and
# playwright-core for the browser tests, at the versions of the committed package-lock.json. Skipped
# when node_modules already matches it.
if ! cmp -s clients/viz/package-lock.json clients/viz/node_modules/.coevo-package-lock.json; then
  echo "coevo setup: npm ci in clients/viz"
  (cd clients/viz && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  cp clients/viz/package-lock.json clients/viz/node_modules/.coevo-package-lock.json
fi

# ccache in its depend mode: it keys a compile by the compiler's own list of headers (-MD) instead
# of running the preprocessor first, which on a cold cache (CI's fresh machine) cost 0.4-0.6 s a
# file, about 12% of the build, for nothing (docs/TESTING.md "Build time"). The sloppiness lets it
# cache a test source of a clang build, which reuses a precompiled header (tests/precompiled.h).
launcher=()
if command -v ccache >/dev/null; then
  launcher=("-DCMAKE_CXX_COMPILER_LAUNCHER=env;CCACHE_DEPEND=1;CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime;ccache")
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
cmake --build build --parallel "$(nproc)"
