#!/usr/bin/env bash
# Target (a) of the engines' study in MuJoCo: the best pairs of 5 seeded co-evolutions (10 x 12)
# per robot at the rung where its random pairs pass (b), re-simulated at the check physics (half
# the timestep). Usage: run-coevolutions.sh ROBOT:HZ ... (from the repository root).
set -euo pipefail
coevo=build/clients/cli/coevo
here=docs/results/physics/engines
for arg in "$@"; do
  robot=${arg%%:*} hz=${arg##*:}
  spec="$here/mujoco-${hz}hz-spec.json"
  python3 -c "import json; json.dump({'physics': {'engine': 'ENGINE_MUJOCO', 'timestep_s': 1.0 / $hz}}, open('$spec', 'w'))"
  for seed in 1 2 3 4 5; do
    dir="$here/runs/$robot-${hz}hz-seed$seed"
    [ -f "$dir/summary.json" ] || \
      "$coevo" run --spec "$spec" --robot "$robot" --mode coevolution --generations 10 --population 12 \
        --seed "$seed" --out "$dir" --quiet
  done
done
