#!/usr/bin/env bash
# Every test: set up and build with tests, then run them all through ctest in two tiers. The unit
# tier (GoogleTest and the checks of the build, seconds each) first, so that a defect fails in
# minutes; then the integration tier (label `integration`: the CLI, live servers, the browser
# pages, MPI, the Python client and the installed package, as a user runs them). The benchmarks
# are not built here (no test runs them): `cmake -DCOEVO_BUILD_BENCH=ON`, the default of a plain
# configure, builds them (docs/TESTING.md).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DCOEVO_BUILD_TESTS=ON -DCOEVO_BUILD_BENCH=OFF
tier() { ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600 "$@"; }
echo "== coevo tests: the unit tier ($(date +%T))"
tier -LE integration
echo "== coevo tests: the integration tier ($(date +%T))"
tier -L integration
