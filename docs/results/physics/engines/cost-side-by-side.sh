#!/usr/bin/env bash
# spider17's cost per evaluation, one thread, in the Bullet hinge world at its converging setting
# (1920 Hz, 150 iterations) and in MuJoCo at 960 and 480 Hz, alternated in one run (user CPU s of
# 2 evaluations, 3 rounds). Usage: cost-side-by-side.sh (from the repository root).
set -euo pipefail
coevo=build/clients/cli/coevo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo '{"timestep_s": 0.0005208333333333333, "solver_iterations": 150}' >"$tmp/bullet.json"
echo '{"engine": "ENGINE_MUJOCO", "timestep_s": 0.0010416666666666667}' >"$tmp/mujoco960.json"
echo '{"engine": "ENGINE_MUJOCO"}' >"$tmp/mujoco480.json"
echo "round,setting,user_s_per_evaluation"
for round in 1 2 3; do
  for setting in bullet mujoco960 mujoco480; do
    s=$( { /usr/bin/time -f "%U" "$coevo" evaluate --robot spider17 --count 2 --seed 1 --threads 1 \
           --params "$tmp/$setting.json" >/dev/null; } 2>&1 )
    python3 -c "print('$round,$setting,' + format($s / 2, '.3f'))"
  done
done
