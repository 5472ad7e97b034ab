#!/usr/bin/env bash
# Every test: set up and build with tests, then run them all through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DCOEVO_BUILD_TESTS=ON -DCOEVO_BUILD_BENCH=ON
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600
