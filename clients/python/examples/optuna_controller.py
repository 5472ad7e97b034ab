#!/usr/bin/env python3
"""Embeds coevo in a larger workflow: an Optuna study (TPE, fixed seed, in-memory storage) that
optimizes the 32 controller weights of worm5 (hidden size 5: 6 * 5 + 2 weights) with no motion
sequence, each trial one Evaluate call on the server; no experiment is created.

    coevo serve --listen 127.0.0.1:50051 &
    pip install --no-index --no-build-isolation ./clients/python   # once (clients/python/README.md)
    python3 clients/python/examples/optuna_controller.py --server 127.0.0.1:50051
"""
import argparse
import sys

import numpy as np
import optuna

import coevo_client


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--robot", default="worm5")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--steps", type=int, default=20, help="control steps per evaluation")
    parser.add_argument("--hidden", type=int, default=5, help="hidden neurons: 6 * hidden + 2 weights")
    parser.add_argument("--bound", type=float, default=2.0, help="weights in [-bound, bound]")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    weights = 6 * args.hidden + 2

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with coevo_client.Client(args.server) as client:
        client.wait_ready(10)

        def objective(trial: optuna.Trial) -> float:
            w = np.array([trial.suggest_float(f"w{i:02d}", -args.bound, args.bound) for i in range(weights)])
            pair = coevo_client.pair(weights=w, hidden_size=args.hidden)  # no motion sequence
            (evaluation,) = client.evaluate([pair], robot=args.robot, physics={"control_steps": args.steps})
            if evaluation.failed:
                trial.set_user_attr("failure_reason", evaluation.failure_reason)
            return evaluation.distance_cm

        study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=args.seed))
        study.optimize(objective, n_trials=args.trials)

    best = study.best_trial
    print(f"{len(study.trials)} trials of {weights} weights on {args.robot} ({args.steps} control steps): "
          f"best {best.value:.3f} cm at trial {best.number}")
    print("best weights: " + " ".join(f"{best.params[f'w{i:02d}']:.4f}" for i in range(weights)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
