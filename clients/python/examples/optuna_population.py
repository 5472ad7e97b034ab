#!/usr/bin/env python3
"""Optuna drives the controller population of a co-evolution on a coevo server, while the
server's configuration GA drives the motion sequences: the experiment's controllers are external
(CONTROLLER_OPTIMIZER_EXTERNAL), so each generation's weights are Optuna trials (its ask/tell
interface, a seeded sampler) proposed to the server (Propose); the server pairs them with
collaborators from its GA's population, evaluates the pairs (its Run) and credits them; their
credited fitness (GetProposalResults) goes back to Optuna, which proposes the next generation.
The same seeds give the same history, bit for bit.

    coevo serve --listen 127.0.0.1:50051 &
    pip install --no-index --no-build-isolation ./clients/python   # once (clients/python/README.md)
    python3 clients/python/examples/optuna_population.py --server 127.0.0.1:50051 --generations 3 --population 4
"""
import argparse
import json
import sys
from typing import Any, Dict, List, Optional

import numpy as np
import optuna
from google.protobuf import json_format

import coevo_client


def sampler_of(name: str, seed: int) -> Any:
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed)
    raise SystemExit(f"--sampler: unknown sampler {name!r} (tpe, random or cmaes)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--robot", default="worm5")
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--population", type=int, default=4, help="individuals per generation, each population")
    parser.add_argument("--steps", type=int, default=20, help="control steps per evaluation")
    parser.add_argument("--seed", type=int, default=1, help="the experiment's seed")
    parser.add_argument("--sampler", default="tpe", help="tpe, random or cmaes")
    parser.add_argument("--sampler-seed", type=int, default=1)
    parser.add_argument("--history-out", help="write the experiment's history (JSON) here")
    # As the CLI's client flags (docs/SERVICE.md, "Security"): plaintext to a loopback server by default.
    parser.add_argument("--tls", action="store_true", help="TLS, trusting the system's CAs (or --tls-ca)")
    parser.add_argument("--tls-ca", help="PEM file of the CA that signed the server's certificate (implies TLS)")
    parser.add_argument("--tls-cert", help="PEM file of this client's certificate, for a server that asks")
    parser.add_argument("--tls-key", help="PEM file of its private key")
    parser.add_argument("--token-file", help="file holding this client's bearer token, on one line")
    args = parser.parse_args()
    if (args.tls_cert is None) != (args.tls_key is None):
        parser.error("--tls-cert and --tls-key come together")

    def read(path: Optional[str]) -> Optional[bytes]:
        if path is None:
            return None
        try:
            with open(path, "rb") as f:
                return f.read()
        except OSError as e:
            parser.error(f"{path}: {e.strerror}")

    spec = {
        "name": "optuna-controllers",
        "robot": args.robot,
        "mode": "MODE_COEVOLUTION",
        "generations": args.generations,
        "seed": args.seed,
        "physics": {"control_steps": args.steps},
        "configuration_ga": {"population_size": args.population},
        "controller_optimizer": "CONTROLLER_OPTIMIZER_EXTERNAL",
        "external_controllers": {"population_size": args.population},
    }
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    token_bytes = read(args.token_file)
    with coevo_client.Client(args.server, tls=args.tls or None,
                             token=token_bytes.decode().strip() if token_bytes is not None else None,
                             root_certificates=read(args.tls_ca), certificate_chain=read(args.tls_cert),
                             private_key=read(args.tls_key)) as client:
        client.wait_ready(10)
        exp = client.create_experiment(spec)
        exp.run(on_progress=lambda progress: False)  # the server evaluates; the stream is not needed
        (awaited,) = exp.refresh().awaiting
        size = exp.spec.external_controllers.population_size
        bound = exp.spec.external_controllers.weight_bound
        names = [f"w{i:02d}" for i in range(awaited.genome_length)]
        print(f"{exp.id}: {args.robot}, {args.generations} generations of {size} controllers "
              f"({awaited.genome_length} weights in [-{bound:g}, {bound:g}]) from Optuna's {args.sampler} "
              f"sampler, motion sequences from the server's GA")

        study = optuna.create_study(direction="maximize", sampler=sampler_of(args.sampler, args.sampler_seed))
        generation = awaited.generation
        while not exp.done:
            trials = [study.ask() for _ in range(size)]
            weights = np.array([[t.suggest_float(n, -bound, bound) for n in names] for t in trials])
            exp.propose("controllers", generation, weights)
            results = exp.wait_for_results("controllers", generation)
            for trial, fitness, failed, evaluated in zip(trials, results.fitness, results.failed, results.evaluated):
                if evaluated and not failed:
                    study.tell(trial, float(fitness))
                else:
                    study.tell(trial, state=optuna.trial.TrialState.FAIL)
            told = results.fitness[results.evaluated & ~results.failed]
            if told.size:
                print(f"generation {generation}: best {told.max():.3f} cm, mean {told.mean():.3f} "
                      f"(Optuna's best so far {study.best_value:.3f})")
            else:
                print(f"generation {generation}: no successful evaluation")
            if not results.complete:  # the experiment ended inside this generation (its budget)
                break
            generation += 1
            exp.refresh()

        history = exp.history()
        best_pair = exp.best()
        print(f"{exp.id} {exp.state_name}: {exp.evaluations} evaluations, best pair "
              f"{best_pair.evaluation.distance_cm if best_pair else 0:.3f} cm")
        if args.history_out:
            rows: List[Dict[str, Any]] = [json_format.MessageToDict(r, preserving_proto_field_name=True)
                                          for r in history]
            with open(args.history_out, "w") as f:
                json.dump(rows, f, indent=1)
    return 0 if exp.state == coevo_client.COMPLETED else 1


if __name__ == "__main__":
    sys.exit(main())
