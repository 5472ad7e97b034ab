#!/usr/bin/env python3
"""Drives a co-evolution from the client: create an experiment, then loop ask pairs -> evaluate
them on the server -> tell their distances, until the experiment is COMPLETED; prints each
generation's rows as they complete.

    coevo serve --listen 127.0.0.1:50051 &
    pip install --no-index --no-build-isolation ./clients/python   # once (clients/python/README.md)
    python3 clients/python/examples/coevolve.py --server 127.0.0.1:50051

The defaults are a small budget (6 + 6 individuals, 3 generations, 20 control steps) that ends in
a few seconds. Where the evaluations run is up to the client: here the server's Evaluate, but any
simulator may produce the distances that are told.
"""
import argparse
import os
import sys
import time
from typing import Sequence

import coevo_client


def print_rows(rows: Sequence[coevo_client.pb.GenerationStats]) -> None:
    for r in rows:
        population = "configuration" if r.population == coevo_client.CONFIGURATION else "controllers"
        print(f"generation {r.generation} {population}: evaluations {r.evaluations} best {r.best:.3f} "
              f"mean {r.mean:.3f} sd {r.stddev:.3f} best_so_far {r.best_so_far:.3f}", flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--robot", default="worm5")
    parser.add_argument("--mode", choices=["coevolution", "controllers", "joint"], default="coevolution")
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--population", type=int, default=6, help="size of both populations")
    parser.add_argument("--steps", type=int, default=20, help="control steps per evaluation")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--batch", type=int, default=16, help="pairs asked, evaluated and told at once")
    parser.add_argument("--client-key", default=f"coevolve-{os.getpid()}")
    args = parser.parse_args()

    spec = {
        "name": "coevolve.py",
        "robot": args.robot,
        "mode": {"controllers": "MODE_CONTROLLERS", "joint": "MODE_JOINT"}.get(args.mode, "MODE_COEVOLUTION"),
        "generations": args.generations,
        "seed": args.seed,
        "physics": {"control_steps": args.steps},
        "configuration_ga": {"population_size": args.population},
        "controller_ga": {"population_size": args.population},
    }
    with coevo_client.Client(args.server) as client:
        client.wait_ready(10)
        exp = client.create_experiment(spec)
        print(f"experiment {exp.id}: {args.mode} on {args.robot}, {args.generations} generations", flush=True)
        printed = 0
        start = time.monotonic()
        while True:
            tasks = exp.ask_pairs(args.batch, client_key=args.client_key)
            if not tasks:
                if tasks.done:
                    break
                time.sleep(0.05)  # the rest of the generation is leased to other clients
                continue
            evaluations = exp.evaluate(tasks)
            generation_before = exp.generation
            exp.tell(zip(tasks, evaluations))
            if exp.generation != generation_before or exp.done:
                rows = exp.history()
                print_rows(rows[printed:])
                printed = len(rows)
            if exp.done:
                break
        exp.refresh()
        rows = exp.history()
        print_rows(rows[printed:])
        best = exp.best()
        print(f"{exp.id} {exp.state_name}: {exp.evaluations} evaluations, best {exp.best_distance_cm:.3f} cm "
              f"(generation {best.generation if best else '-'}), {time.monotonic() - start:.1f} s", flush=True)
        return 0 if exp.state == coevo_client.COMPLETED else 1


if __name__ == "__main__":
    sys.exit(main())
