#!/usr/bin/env bash
# The main job: set up and build, then evaluate the four paper robots with seeded random genomes
# and print their distances.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DCOEVO_BUILD_TESTS=OFF -DCOEVO_BUILD_BENCH=OFF
for robot in worm5 linear7 quadruped16 spider17; do
  echo "== $robot: 8 random (motion sequence, controller) pairs, seed 1, default physics"
  build/clients/cli/coevo evaluate --robot "$robot" --count 8 --seed 1 --format table
done
