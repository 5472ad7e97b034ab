#!/usr/bin/env bash
# The main job: set up and build, evaluate the four paper robots with seeded random genomes in both
# engines, then run a short co-evolution of the paper's worm5 at a physics that holds for it
# (MuJoCo at 960 Hz: docs/PHYSICS.md, "The engines side by side") and plot it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh -DCOEVO_BUILD_TESTS=OFF -DCOEVO_BUILD_BENCH=OFF
coevo=build/clients/cli/coevo
mkdir -p runs
echo '{"engine": "ENGINE_MUJOCO", "timestep_s": 0.0010416666666666667}' >runs/mujoco-960hz.json
echo '{"physics": {"engine": "ENGINE_MUJOCO", "timestep_s": 0.0010416666666666667}}' >runs/mujoco-960hz-spec.json
for robot in worm5 linear7 quadruped16 spider17; do
  echo "== $robot: 4 random (motion sequence, controller) pairs, seed 1, the Bullet hinge world's default physics"
  "$coevo" evaluate --robot "$robot" --count 4 --seed 1 --format table
  echo "== $robot: the same pairs in MuJoCo at 960 Hz"
  "$coevo" evaluate --robot "$robot" --count 4 --seed 1 --format table --params runs/mujoco-960hz.json
done
out=runs/worm5-demo
rm -rf "$out"
echo "== worm5: a short co-evolution in MuJoCo at 960 Hz (10 generations of 20 per population, seed 1) into $out"
"$coevo" run --spec runs/mujoco-960hz-spec.json --robot worm5 --mode coevolution --generations 10 --population 20 \
  --seed 1 --out "$out"
"$coevo" plot "$out" --out "$out/fitness.png"
