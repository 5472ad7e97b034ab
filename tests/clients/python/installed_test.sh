#!/usr/bin/env bash
# The Python client as a user installs it: `pip install ./clients/python` into a fresh virtual
# environment (created with --system-site-packages, for Debian's grpcio, protobuf and numpy),
# offline, from a copy of the sources that is removed afterwards; then pytest, run from that
# temporary directory with the environment's interpreter, so that test_client.py and the examples
# can only import the installed package.
#
# Usage: installed_test.sh COEVO_BIN SOURCE_DIR [pytest arguments]
# PROTOC and GRPC_PYTHON_PLUGIN, when set, are the compiler the package build uses (ctest sets them
# to the build's). PYTHON is the interpreter the environment is made from (default /usr/bin/python3).
set -euo pipefail
coevo=$(realpath "$1")
src=$(realpath "$2")
shift 2
python=${PYTHON:-/usr/bin/python3}

work=$(mktemp -d -t coevo-python.XXXXXX)
trap 'rm -rf "$work"' EXIT
start_us=${EPOCHREALTIME/./}

# What `pip install ./clients/python` reads: the package and the protos (../../proto).
mkdir -p "$work/repo/clients"
cp -r "$src/clients/python" "$work/repo/clients/python"
cp -r "$src/proto" "$src/CMakeLists.txt" "$work/repo/"
rm -rf "$work/repo/clients/python/build" "$work/repo/clients/python/"*.egg-info "$work/repo/clients/python/coevo_client/v1"

# --without-pip: the environment's pip is Debian's, seen through the system site packages (the
# same pip 23 that `python3 -m venv` would copy in, without the seconds that copying takes).
"$python" -m venv --system-site-packages --without-pip "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-index --no-build-isolation \
  "$work/repo/clients/python"
rm -rf "$work/repo"
took_ms=$(( (${EPOCHREALTIME/./} - start_us) / 1000 ))
echo "installed_test.sh: virtual environment and pip install in $((took_ms / 1000)).$(printf %03d $((took_ms % 1000))) s"

cd "$work"
COEVO_BIN="$coevo" COEVO_SOURCE_DIR="$src" "$work/venv/bin/python" -m pytest -q -p no:cacheprovider \
  "$src/tests/clients/python" "$@"
