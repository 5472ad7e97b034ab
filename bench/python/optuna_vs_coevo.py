#!/usr/bin/env python3
"""Time per trial, side by side in one run: Optuna's own ask/tell loop on SQLite storage against
coevo's Ask and Tell through the Python client (clients/python), for the same number of trials.

Optuna: optuna.storages.RDBStorage on sqlite:///<dir>/optuna.db; per trial study.ask(), the
trial's parameters suggested (--params of them), study.tell() with a trivial objective.
coevo: a `coevo serve` with its SQLite store in the same <dir> (WAL, synchronous=FULL: a tell is
acknowledged once committed); an experiment in controllers mode whose population is the number of
trials (or --population, then several generations); per trial ask one candidate, tell a trivial
fitness computed from its weights at once. No simulation on either side: this is the service
round trip with durability.

    ninja -C build coevo                                # and coevo_client installed (clients/python/README.md)
    venv/bin/python bench/python/optuna_vs_coevo.py --trials 200

Prints median and p99 per trial for both, and the ratio. --server uses a running server instead
of starting one (its store, wherever it is, is then what is measured).
"""
import argparse
import os
import re
import shutil
import signal
import statistics
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import optuna

import coevo_client

REPO = Path(__file__).resolve().parents[2]


def percentile(values, q):
    """Nearest-rank percentile, q in [0, 100]."""
    ordered = sorted(values)
    rank = max(1, min(len(ordered), int(-(-q * len(ordered) // 100))))
    return ordered[rank - 1]


def summary(times_s):
    return {"median_ms": statistics.median(times_s) * 1e3, "p99_ms": percentile(times_s, 99) * 1e3,
            "mean_ms": statistics.fmean(times_s) * 1e3, "total_s": sum(times_s)}


def bench_optuna(directory, trials, warmup, params, sampler, seed):
    storage = optuna.storages.RDBStorage(f"sqlite:///{directory}/optuna.db")
    if sampler == "tpe":
        chosen = optuna.samplers.TPESampler(seed=seed)
    else:
        chosen = optuna.samplers.RandomSampler(seed=seed)
    study = optuna.create_study(study_name=f"bench-{params}", storage=storage, sampler=chosen,
                                direction="maximize")
    times = []
    for i in range(warmup + trials):
        start = time.perf_counter()
        trial = study.ask()
        xs = [trial.suggest_float(f"w{j:02d}", -2.0, 2.0) for j in range(params)]
        study.tell(trial, -sum(x * x for x in xs))
        if i >= warmup:
            times.append(time.perf_counter() - start)
    assert len(study.trials) == warmup + trials
    return times


def bench_coevo(client, trials, warmup, population, client_key="bench"):
    total = warmup + trials
    population = population or total
    generations = -(-total // population)
    exp = client.create_experiment({
        "name": "optuna_vs_coevo",
        "robot": "worm5",
        "mode": "MODE_CONTROLLERS",
        "generations": generations,
        "controller_ga": {"population_size": population},
        "physics": {"control_steps": 20},
    })
    times, asks, tells = [], [], []
    for i in range(total):
        start = time.perf_counter()
        (task,) = exp.ask(coevo_client.CONTROLLERS, 1, client_key=client_key)
        asked = time.perf_counter()
        fitness = -sum(w * w for w in task.pair.controller.weights)
        response = exp.tell([(task.id, fitness)])
        end = time.perf_counter()
        if i >= warmup:
            times.append(end - start)
            asks.append(asked - start)
            tells.append(end - asked)
        assert response.accepted == 1
    exp.refresh()
    assert exp.evaluations == total, exp
    state = exp.state_name
    exp.delete()
    return times, asks, tells, state, population, generations


class LocalServer:
    def __init__(self, binary, directory, threads):
        self.process = subprocess.Popen(
            [str(binary), "serve", "--listen", "127.0.0.1:0", "--db", str(Path(directory) / "coevo.db"),
             "--threads", str(threads)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        line = self.process.stderr.readline()
        m = re.search(r"listening on port (\d+)", line)
        if not m:
            self.process.kill()
            raise SystemExit(f"coevo serve did not start: {line.strip()}")
        self.target = f"127.0.0.1:{m.group(1)}"
        threading.Thread(target=self.process.stderr.read, daemon=True).start()

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        self.process.wait(timeout=30)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--warmup", type=int, default=5, help="first trials of each, not counted")
    parser.add_argument("--params", type=int, nargs="+", default=[1],
                        help="Optuna parameters per trial, one run each (32: as many as coevo's controller "
                             "genome; about 10 times slower per trial)")
    parser.add_argument("--sampler", choices=["random", "tpe"], default="random",
                        help="Optuna sampler (random: the storage round trip, the least sampler cost)")
    parser.add_argument("--population", type=int, default=0,
                        help="coevo population (default: every trial in one generation)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--server", help="a running coevo server (default: start one in --dir)")
    parser.add_argument("--coevo-bin", default=os.environ.get("COEVO_BIN", str(REPO / "build/clients/cli/coevo")))
    parser.add_argument("--dir", help="where both SQLite files go (default: a new temporary directory)")
    args = parser.parse_args()

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    directory = args.dir or tempfile.mkdtemp(prefix="optuna_vs_coevo.")
    Path(directory).mkdir(parents=True, exist_ok=True)
    server = None if args.server else LocalServer(args.coevo_bin, directory, threads=1)
    target = args.server or server.target
    try:
        with coevo_client.Client(target) as client:
            client.wait_ready(20)
            coevo_times, asks, tells, state, population, generations = bench_coevo(client, args.trials, args.warmup,
                                                                      args.population)
        optuna_runs = {p: bench_optuna(directory, args.trials, args.warmup, p, args.sampler, args.seed)
                       for p in args.params}
    finally:
        if server:
            server.stop()
        if not args.dir:
            shutil.rmtree(directory, ignore_errors=True)

    print(f"{args.trials} trials each (after {args.warmup} warm-up), both SQLite files in "
          f"{args.dir or 'a temporary directory under ' + tempfile.gettempdir()}")
    print(f"optuna {optuna.__version__}, {args.sampler} sampler; coevo server {target}, controllers mode, "
          f"population {population} x {generations} generation(s), ended {state}")
    print(f"{'':38s} {'median ms':>10s} {'p99 ms':>10s} {'mean ms':>10s} {'total s':>9s}")
    c = summary(coevo_times)
    print(f"{'coevo Ask + Tell (1 candidate)':38s} {c['median_ms']:10.3f} {c['p99_ms']:10.3f} "
          f"{c['mean_ms']:10.3f} {c['total_s']:9.3f}")
    for label, part in (("  of which Ask", asks), ("  of which Tell (committed)", tells)):
        x = summary(part)
        print(f"{label:38s} {x['median_ms']:10.3f} {x['p99_ms']:10.3f} {x['mean_ms']:10.3f} {x['total_s']:9.3f}")
    for p, times in optuna_runs.items():
        o = summary(times)
        print(f"{f'optuna ask + tell ({p} param' + ('s' if p != 1 else '') + ')':38s} {o['median_ms']:10.3f} "
              f"{o['p99_ms']:10.3f} {o['mean_ms']:10.3f} {o['total_s']:9.3f}")
    for p, times in optuna_runs.items():
        o = summary(times)
        print(f"ratio optuna ({p} param{'s' if p != 1 else ''}) / coevo: median {o['median_ms'] / c['median_ms']:.1f}x, "
              f"p99 {o['p99_ms'] / c['p99_ms']:.1f}x")


if __name__ == "__main__":
    main()
