#!/usr/bin/env bash
# The MuJoCo rows of the engines' convergence study (docs/PHYSICS.md, "The engines side by side"),
# target (b): 64 random pairs per robot on the MuJoCo ladder (240, 480 and 960 Hz, and the 3840 Hz
# reference with the start lifted by 1 um, the chaos check) against its 3840 Hz reference, and the
# legged robots at 1920 Hz. Target (a): run-coevolutions.sh. Cost measured side by side:
# cost-side-by-side.sh. Cross-engine agreement: agreement.py. The reference itself, checked: the
# first 16 of the same random pairs at 3840 Hz against 7680 Hz (rungs-ROBOT-7680). btMultiBody:
# worm5's rungs by hand (PHYSICS.md), the other robots' below (rungs-ROBOT-multibody). Run from the repository root after
# scripts/setup.sh; about 40 minutes on 2 cores.
set -euo pipefail
coevo=build/clients/cli/coevo
here=docs/results/physics/engines
for robot in worm5 linear7 quadruped16 spider17; do
  [ -f "$here/rungs-$robot/rungs.csv" ] || \
    "$coevo" physics-check --robot "$robot" --random-pairs 64 --ladder "$here/ladder-mujoco.json" --out "$here/rungs-$robot"
done
for robot in quadruped16 spider17; do
  [ -f "$here/rungs-$robot-1920/rungs.csv" ] || \
    "$coevo" physics-check --robot "$robot" --random-pairs 64 --ladder "$here/ladder-mujoco-1920.json" \
      --out "$here/rungs-$robot-1920"
done
for robot in worm5 linear7 quadruped16 spider17; do
  [ -f "$here/rungs-$robot-7680/rungs.csv" ] || \
    "$coevo" physics-check --robot "$robot" --random-pairs 16 --ladder "$here/ladder-mujoco-7680.json" \
      --threads 1 --out "$here/rungs-$robot-7680"
done
# btMultiBody on the other robots: the first 16 random pairs at 480 and 960 Hz against 1920 Hz/150 it.
for robot in linear7 quadruped16 spider17; do
  [ -f "$here/rungs-$robot-multibody/rungs.csv" ] || \
    "$coevo" physics-check --robot "$robot" --random-pairs 16 --ladder "$here/ladder-multibody-legged.json" \
      --threads 1 --out "$here/rungs-$robot-multibody"
done
