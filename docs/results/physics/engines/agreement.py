#!/usr/bin/python3
"""Agreement between the engines: Spearman's rho of the Bullet hinge world's reference distances
and MuJoCo's reference distances over the same seeded random pairs (seed 1, index i of each robot).
Usage: /usr/bin/python3 docs/results/physics/engines/agreement.py (from the repository root); writes
docs/results/physics/engines/agreement.md."""
import csv

import numpy as np

ROOT = "docs/results/physics"
BULLET = {  # the Bullet hinge world's finest reference over each robot's random pairs
    "worm5": (f"{ROOT}/holds/rungs-worm5/evaluations.csv", "1920 Hz, 150 it"),
    "linear7": (f"{ROOT}/holds/rungs-linear7-3840/evaluations.csv", "3840 Hz, 180 it"),
    "quadruped16": (f"{ROOT}/fine-rungs/evaluations.csv", "1920 Hz, 150 it"),
    "spider17": (f"{ROOT}/fine-rungs/evaluations.csv", "1920 Hz, 150 it"),
}


def references(path, robot):
    out = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            if row["robot"] == robot and row["source"] == "random" and row["rung"] == "reference":
                out[int(row["index"])] = float(row["distance_cm"])
    return out


def ranks(x):
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # average ties
    for v in np.unique(x):
        idx = np.where(x == v)[0]
        r[idx] = r[idx].mean()
    return r


def spearman(a, b):
    return float(np.corrcoef(ranks(np.array(a)), ranks(np.array(b)))[0, 1])


lines = ["| robot | random pairs | Bullet hinge reference | MuJoCo reference | Spearman ρ | median distance, Bullet / MuJoCo (cm) |",
         "|---|---:|---|---|---:|---|"]
for robot, (path, name) in BULLET.items():
    bullet = references(path, robot)
    mujoco = references(f"{ROOT}/engines/rungs-{robot}/evaluations.csv", robot)
    common = sorted(set(bullet) & set(mujoco))
    a = [bullet[i] for i in common]
    b = [mujoco[i] for i in common]
    lines.append(f"| {robot} | {len(common)} | {name} | 3840 Hz, Newton | {spearman(a, b):.3f} | "
                 f"{np.median(a):.2f} / {np.median(b):.2f} |")
open(f"{ROOT}/engines/agreement.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
