#!/usr/bin/env bash
# The main job: set up and build, evaluate the four paper robots with seeded random genomes in both
# engines, then run a short co-evolution of the paper's worm5 at the default physics (MuJoCo at
# 960 Hz, where distances hold: docs/PHYSICS.md, "The engines side by side") and plot it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DCOEVO_BUILD_TESTS=OFF -DCOEVO_BUILD_BENCH=OFF
coevo=build/clients/cli/coevo
mkdir -p runs
echo '{"engine": "ENGINE_BULLET_HINGE"}' >runs/bullet.json
for robot in worm5 linear7 quadruped16 spider17; do
  echo "== $robot: 4 random (motion sequence, controller) pairs, seed 1, the default physics"
  "$coevo" evaluate --robot "$robot" --count 4 --seed 1 --format table
  echo "== $robot: the same pairs in the Bullet hinge world at its defaults"
  "$coevo" evaluate --robot "$robot" --count 4 --seed 1 --format table --params runs/bullet.json
done
out=runs/worm5-demo
rm -rf "$out"
echo "== worm5: a short co-evolution (10 generations of 20 per population, seed 1) into $out"
"$coevo" run --robot worm5 --mode coevolution --generations 10 --population 20 --seed 1 --out "$out"
"$coevo" plot "$out" --out "$out/fitness.png"
