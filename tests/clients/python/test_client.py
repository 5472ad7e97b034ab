"""The Python client, installed as a package, against a live `coevo serve` on port 0.

These tests import the installed coevo_client, never the source tree's: installed_test.sh installs
it into a fresh virtual environment and runs them from a temporary directory (ctest's
python.client). Environment: COEVO_BIN, the coevo binary (default <repo>/build/clients/cli/coevo).
By hand, with the package installed in the interpreter that runs pytest:

    tests/clients/python/installed_test.sh build/clients/cli/coevo .     # what ctest runs
    venv/bin/python -m pytest -q tests/clients/python                   # an environment of your own
"""
import csv
import json
import math
import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import coevo_client
from coevo_client import pb

REPO = Path(__file__).resolve().parents[3]

COEVO_BIN = Path(os.environ.get("COEVO_BIN", REPO / "build" / "clients" / "cli" / "coevo"))
# Long enough that the protocol tests' few calls never outlive a lease on a loaded machine; the lease
# test waits it out once.
LEASE_S = 2.0
EXAMPLES = REPO / "clients" / "python" / "examples"

# Small and quick: 6 + 6 individuals, 3 generations, 20 control steps (36 evaluations).
SPEC = {
    "robot": "worm5",
    "generations": 3,
    "seed": 7,
    "physics": {"control_steps": 20},
    "configuration_ga": {"population_size": 6},
    "controller_ga": {"population_size": 6},
}
# Controllers only, for the ask/tell protocol tests (no evaluation needed).
CONTROLLERS_SPEC = {
    "robot": "worm5",
    "mode": "MODE_CONTROLLERS",
    "generations": 2,
    "physics": {"control_steps": 20},
    "controller_ga": {"population_size": 4},
}
POPULATION_NAMES = {pb.POPULATION_CONFIGURATION: "configuration", pb.POPULATION_CONTROLLERS: "controllers"}


# -- the server ----------------------------------------------------------------------------------


class Server:
    def __init__(self, process, port, lines):
        self.process = process
        self.port = port
        self.target = f"127.0.0.1:{port}"
        self.lines = lines  # stderr after the first line


def _start_server(db, *flags):
    """`coevo serve` on a free port of 127.0.0.1 over `db`, with further `flags` (test_security.py:
    TLS and tokens)."""
    assert COEVO_BIN.exists(), f"no coevo binary at {COEVO_BIN} (set COEVO_BIN)"
    process = subprocess.Popen(
        [str(COEVO_BIN), "serve", "--listen", "127.0.0.1:0", "--db", str(db), "--lease-s", str(LEASE_S), *flags],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = queue.Queue()

    def drain():
        for line in process.stderr:
            lines.put(line)
        lines.put(None)

    threading.Thread(target=drain, daemon=True).start()
    deadline = time.monotonic() + 30
    while True:
        try:
            line = lines.get(timeout=max(0.1, deadline - time.monotonic()))
        except queue.Empty:
            line = None
        if line is None:
            process.kill()
            pytest.fail("coevo serve did not say which port it listens on")
        m = re.search(r"coevo serve: listening on port (\d+)", line)
        if m:
            return Server(process, int(m.group(1)), lines)
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail("coevo serve did not start in 30 s")


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = _start_server(tmp_path_factory.mktemp("serve") / "coevo.db")
    with coevo_client.Client(s.target) as c:
        c.wait_ready(20)
        assert c.health() == "SERVING"
        assert c.health("coevo.v1.CoevoService") == "SERVING"
    yield s
    s.process.send_signal(signal.SIGTERM)
    try:
        rc = s.process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        s.process.kill()
        pytest.fail("coevo serve did not stop within 20 s of SIGTERM")
    assert rc == 0, f"coevo serve exited with {rc}"


@pytest.fixture
def client(server):
    with coevo_client.Client(server.target, timeout_s=30) as c:
        yield c


@pytest.fixture
def make_experiment(client):
    """Creates experiments and deletes them afterwards (the server limits how many may run)."""
    made = []

    def make(spec):
        exp = client.create_experiment(spec)
        made.append(exp)
        return exp

    yield make
    for exp in made:
        try:
            exp.delete()
        except coevo_client.NotFound:
            pass


# -- the same spec run by `coevo run` --------------------------------------------------------------


def _format_rows(rows):
    """History rows as history.csv writes them (%.9g)."""
    return [[POPULATION_NAMES[r.population], str(r.generation), str(r.evaluations), str(r.individuals),
             str(r.failed)] + [format(v, ".9g") for v in (r.best, r.mean, r.stddev, r.best_so_far)]
            for r in rows]


@pytest.fixture(scope="module")
def cli_history(tmp_path_factory):
    work = tmp_path_factory.mktemp("cli")
    (work / "spec.json").write_text(json.dumps(SPEC))
    subprocess.run([str(COEVO_BIN), "run", "--spec", str(work / "spec.json"), "--out", str(work / "run"), "--quiet"],
                   check=True, timeout=120, capture_output=True)
    with open(work / "run" / "history.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["population", "generation", "evaluations", "individuals", "failed", "best", "mean",
                       "stddev", "best_so_far"]
    assert len(rows) == 1 + 2 * SPEC["generations"]
    return rows[1:]


def _drive(exp, batch=16, client_key="driver"):
    """Ask pairs, evaluate them on the server, tell: until the experiment ends."""
    rounds = 0
    while True:
        tasks = exp.ask_pairs(batch, client_key=client_key)
        if not tasks:
            if tasks.done:
                return rounds
            time.sleep(0.02)
            continue
        exp.tell(zip(tasks, exp.evaluate(tasks)))
        rounds += 1
        assert rounds < 1000


# -- tests -----------------------------------------------------------------------------------------


def test_create_get_list(client, make_experiment):
    a = make_experiment(dict(SPEC, name="a"))
    b = make_experiment(pb.ExperimentSpec(name="b", robot="worm5", generations=2))
    assert a.id and b.id and a.id != b.id
    assert a.state == coevo_client.CREATED and a.state_name == "CREATED"
    # The spec comes back resolved: every default filled in.
    assert a.spec.name == "a" and a.spec.generations == 3 and a.spec.physics.control_steps == 20
    assert b.spec.controller_ga.population_size == 60 and b.spec.seed == 1
    got = client.experiment(a.id)
    assert got.id == a.id and got.spec == a.spec and got.generation == 0 and got.evaluations == 0
    ids = [e.id for e in client.experiments()]
    assert a.id in ids and b.id in ids and ids.index(a.id) < ids.index(b.id)
    assert a.best() is None and a.history() == []


def test_ask_tell_loop_matches_coevo_run(make_experiment, cli_history):
    exp = make_experiment(SPEC)
    rounds = _drive(exp, batch=5)
    assert rounds >= 2 * SPEC["generations"]
    exp.refresh()
    assert exp.state == coevo_client.COMPLETED, exp.status_message
    assert exp.evaluations == 2 * 6 * SPEC["generations"]
    # The determinism contract across process and client: the same rows as `coevo run`.
    assert _format_rows(exp.history()) == cli_history
    best = exp.best()
    assert best is not None and best.evaluation.distance_cm == exp.best_distance_cm
    assert format(exp.best_distance_cm, ".9g") == cli_history[-1][8]
    # An ended experiment hands out nothing.
    tasks = exp.ask_pairs(4)
    assert list(tasks) == [] and tasks.state == coevo_client.COMPLETED


def test_tell_is_idempotent(make_experiment):
    exp = make_experiment(CONTROLLERS_SPEC)
    t0, t1 = exp.ask("controllers", 2, client_key="k")
    assert exp.state == coevo_client.RUNNING
    r = exp.tell([(t0.id, 1.25)])
    assert (r.accepted, r.duplicates) == (1, 0)
    r = exp.tell([(t0, 1.25)])  # the same value again: acknowledged, counted as a duplicate
    assert (r.accepted, r.duplicates) == (0, 1)
    r = exp.tell([pb.PairFitness(id=t0.id, distance_cm=1.25), (t1.id, 2.0)])
    assert (r.accepted, r.duplicates) == (1, 1)
    assert r.experiment.evaluations == 2
    with pytest.raises(coevo_client.FailedPrecondition) as e:
        exp.tell([(t0.id, 3.0)])
    assert e.value.field == "results[0]" and "already told" in str(e.value)
    with pytest.raises(coevo_client.FailedPrecondition):
        exp.tell([(t1.id, 2.0, True)])  # told as a success, now as a failure
    assert exp.refresh().evaluations == 2  # nothing counted twice


def test_nan_and_unknown_candidates(make_experiment):
    exp = make_experiment(CONTROLLERS_SPEC)
    (t,) = exp.ask("controllers", 1)
    for bad in (math.nan, math.inf):
        with pytest.raises(coevo_client.InvalidArgument) as e:
            exp.tell([(t.id, bad)])
        assert e.value.field == "results[0].distance_cm" and e.value.code.name == "INVALID_ARGUMENT"
    with pytest.raises(coevo_client.NotFound) as e:
        exp.tell([(t.id + 1000, 1.0)])
    assert e.value.field == "results[0].id"
    assert exp.refresh().evaluations == 0  # a refused batch changes nothing
    r = exp.tell([(t.id, math.nan, True)])  # a failure's value is ignored
    assert r.accepted == 1


def test_unknown_experiment(client):
    with pytest.raises(coevo_client.NotFound) as e:
        client.experiment("exp-none")
    assert e.value.field == "experiment_id" and "exp-none" in str(e.value)
    ghost = coevo_client.Experiment(client, pb.Experiment(id="exp-none"))
    for call in (lambda: ghost.ask_pairs(1), lambda: ghost.tell([(1, 1.0)]), ghost.best, ghost.cancel,
                 ghost.delete, lambda: ghost.evaluate([{}]), lambda: list(ghost.watch())):
        with pytest.raises(coevo_client.NotFound):
            call()
    assert isinstance(coevo_client.NotFound("x"), coevo_client.CoevoError)


def test_bad_spec_names_the_field(client, make_experiment):
    cases = [
        ({"robot": "nosuch"}, coevo_client.InvalidArgument, "spec.robot"),
        ({"generations": 0}, coevo_client.InvalidArgument, "spec.generations"),
        ({"hidden_size": 0}, coevo_client.InvalidArgument, "spec.hidden_size"),
        ({"controller_ga": {"population_size": 1000000}}, coevo_client.ResourceExhausted,
         "spec.controller_ga.population_size"),
        # Refused by the client before sending: the dict does not parse.
        ({"robt": "worm5"}, coevo_client.InvalidArgument, "spec.robt"),
        ({"physics": {"control_step": 5}}, coevo_client.InvalidArgument, "spec.physics.control_step"),
        ({"generations": "many"}, coevo_client.InvalidArgument, "spec.generations"),
    ]
    before = len(client.experiments())
    for spec, error, field in cases:
        with pytest.raises(error) as e:
            client.create_experiment(spec)
        assert e.value.field == field, (spec, str(e.value))
        assert str(e.value).startswith(field + ":")
    assert len(client.experiments()) == before
    exp = make_experiment(CONTROLLERS_SPEC)
    with pytest.raises(coevo_client.FailedPrecondition) as e:
        exp.ask("configuration", 1)  # controllers mode has no configuration population
    assert e.value.field == "population"
    with pytest.raises(coevo_client.InvalidArgument) as e:
        exp.ask("controllers", 0)
    assert e.value.field == "count"
    with pytest.raises(coevo_client.InvalidArgument):
        exp.ask("neither", 1)


def test_evaluate_without_experiment(client, tmp_path):
    weights = [round(math.sin(i + 1.0), 6) for i in range(32)]
    pair = {"motions": {}, "controller": {"hidden_size": 5, "weights": weights}}
    other = {"motions": {"actions": [{"code": "ROTATE", "module": 1, "connector": 0, "angle_deg": 90}]},
             "controller": {"hidden_size": 5, "weights": [-w for w in weights]}}
    evaluations = client.evaluate([pair, other], robot="worm5", physics={"control_steps": 20})
    assert len(evaluations) == 2
    for ev in evaluations:
        assert not ev.failed and math.isfinite(ev.distance_cm)
        assert ev.params.control_steps == 20 and ev.module_count == 5
    # Bit-identical to `coevo evaluate` of the same pair.
    (tmp_path / "motions.json").write_text(json.dumps(pair["motions"]))
    (tmp_path / "controller.json").write_text(json.dumps(pair["controller"]))
    out = subprocess.run([str(COEVO_BIN), "evaluate", "--robot", "worm5", "--motions", str(tmp_path / "motions.json"),
                          "--controller", str(tmp_path / "controller.json"), "--steps", "20", "--threads", "1"],
                         check=True, timeout=60, capture_output=True, text=True).stdout
    local = json.loads(out.splitlines()[0])
    assert local["distance_cm"] == evaluations[0].distance_cm
    assert local["peak_contact_impulse"] == evaluations[0].peak_contact_impulse
    # Bad input.
    with pytest.raises(coevo_client.InvalidArgument) as e:
        client.evaluate([], robot="worm5")
    assert e.value.field == "pairs"
    with pytest.raises(coevo_client.InvalidArgument) as e:
        client.evaluate([pair], robot="worm5", configuration={"name": "x"})
    assert e.value.field == "robot"
    with pytest.raises(coevo_client.ResourceExhausted) as e:
        client.evaluate([pair], physics={"control_steps": 10 ** 6})
    assert e.value.field == "physics.control_steps"


def test_evaluate_in_mujoco_names_the_engine_and_matches_coevo_evaluate(client, tmp_path):
    weights = [round(math.cos(i + 1.0), 6) for i in range(32)]
    pair = {"motions": {}, "controller": {"hidden_size": 5, "weights": weights}}
    physics = {"control_steps": 15, "engine": "ENGINE_MUJOCO"}
    [ev] = client.evaluate([pair], robot="worm5", physics=physics)
    assert not ev.failed and ev.params.engine == coevo_client.pb.ENGINE_MUJOCO
    assert ev.params.mujoco.solver == coevo_client.pb.MUJOCO_SOLVER_NEWTON
    (tmp_path / "motions.json").write_text(json.dumps(pair["motions"]))
    (tmp_path / "controller.json").write_text(json.dumps(pair["controller"]))
    (tmp_path / "physics.json").write_text(json.dumps({"engine": "ENGINE_MUJOCO"}))
    out = subprocess.run([str(COEVO_BIN), "evaluate", "--robot", "worm5", "--motions", str(tmp_path / "motions.json"),
                          "--controller", str(tmp_path / "controller.json"),
                          "--params", str(tmp_path / "physics.json"), "--steps", "15", "--threads", "1"],
                         check=True, timeout=60, capture_output=True, text=True).stdout
    assert json.loads(out.splitlines()[0])["distance_cm"] == ev.distance_cm
    # A Bullet knob with MuJoCo named is refused, naming the field.
    with pytest.raises(coevo_client.InvalidArgument) as e:
        client.evaluate([pair], robot="worm5", physics={"engine": "ENGINE_MUJOCO", "solver_iterations": 10})
    assert "params.solver_iterations: a knob of engine bullet_hinge" in str(e.value)


def test_lease_expires(make_experiment):
    exp = make_experiment(CONTROLLERS_SPEC)
    (a,) = exp.ask("controllers", 1, client_key="A")
    assert a.lease_s == pytest.approx(LEASE_S)
    (b,) = exp.ask("controllers", 1, client_key="B")
    assert b.id != a.id  # A's is leased
    time.sleep(LEASE_S + 0.3)
    # A's lease ran out: B gets A's pair, the same id and genome (pairs come in id order).
    (again,) = exp.ask("controllers", 1, client_key="B")
    assert again.id == a.id
    assert again.pair == a.pair and again.generation == a.generation and again.index == a.index
    assert again.population == a.population
    both = exp.ask("controllers", 2, client_key="B")
    assert sorted(t.id for t in both) == sorted([a.id, b.id])
    assert {t.id: t.pair for t in both}[b.id] == b.pair
    r = exp.tell([(a.id, 0.5)])  # A's late tell is still welcome, once
    assert r.accepted == 1
    assert exp.tell([(again.id, 0.5)]).duplicates == 1  # and B's of the same value a duplicate


def test_same_key_gets_its_own_pending(make_experiment):
    exp = make_experiment(CONTROLLERS_SPEC)
    first = exp.ask("controllers", 2, client_key="K")
    assert len(first) == 2
    second = exp.ask("controllers", 2, client_key="K")
    assert [t.id for t in second] == [t.id for t in first]
    assert [t.pair for t in second] == [t.pair for t in first]
    others = exp.ask("controllers", 4, client_key="L")
    assert len(others) == 2 and not {t.id for t in others} & {t.id for t in first}  # the rest of 4
    more = exp.ask("controllers", 3, client_key="K")
    assert [t.id for t in more] == [t.id for t in first]  # nothing else is free
    waiting = exp.ask("controllers", 1, client_key="M")
    assert list(waiting) == [] and waiting.state == coevo_client.RUNNING and not waiting.done


def test_an_experiment_names_the_keys_holding_its_pairs_and_when_it_was_created(make_experiment):
    exp = make_experiment(CONTROLLERS_SPEC)
    exp.ask("controllers", 3, client_key="worker-1")
    exp.ask("controllers", 1, client_key="worker-2")
    exp.refresh()
    assert exp.leases == {"worker-1": 3, "worker-2": 1}
    assert exp.created_unix_s > 1.7e9


def test_run_streams_progress(make_experiment, cli_history):
    exp = make_experiment(SPEC)
    progress = []
    final = exp.run(on_progress=progress.append)
    assert final is exp and exp.state == coevo_client.COMPLETED, exp.status_message
    assert not progress[0].HasField("row") and not progress[0].done
    assert progress[-1].done and progress[-1].experiment.state == coevo_client.COMPLETED
    rows = [p.row for p in progress if p.HasField("row")]
    assert len(rows) == 2 * SPEC["generations"]
    assert _format_rows(rows) == cli_history  # the server-driven run: the same rows again
    # Watching an ended experiment replays its rows and ends.
    watched = list(exp.watch())
    assert [p.row for p in watched if p.HasField("row")] == rows and watched[-1].done


def test_run_detached_then_watch(make_experiment):
    exp = make_experiment(dict(SPEC, seed=11))
    exp.run(on_progress=lambda p: False)  # starts the run, leaves at once; the server goes on
    assert exp.state in (coevo_client.RUNNING, coevo_client.COMPLETED)
    seen = 0
    for p in exp.watch():
        seen += p.HasField("row")
        last = p
    assert last.done and seen == 2 * SPEC["generations"]
    assert exp.state == coevo_client.COMPLETED and exp.refresh().evaluations == 36
    # In batches: the same rows, the experiment only on the last row of the (single) batch.
    batched = list(exp.watch(min_interval_s=0.2))
    rows = [p for p in batched if p.HasField("row")]
    assert [p.row for p in rows] == list(exp.history())
    assert [p.HasField("experiment") for p in rows] == [False] * (len(rows) - 1) + [True]
    assert batched[-1].done


def test_cancel_and_delete(client):
    exp = client.create_experiment(CONTROLLERS_SPEC)
    (t,) = exp.ask("controllers", 1)
    assert exp.cancel().state == coevo_client.CANCELLED
    assert exp.cancel().state == coevo_client.CANCELLED  # idempotent
    tasks = exp.ask("controllers", 1)
    assert list(tasks) == [] and tasks.state == coevo_client.CANCELLED and tasks.done
    with pytest.raises(coevo_client.FailedPrecondition):
        exp.tell([(t.id, 1.0)])
    exp.delete()
    with pytest.raises(coevo_client.NotFound):
        client.experiment(exp.id)
    with pytest.raises(coevo_client.NotFound):
        exp.delete()


def test_no_server_is_unavailable():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with coevo_client.Client(f"127.0.0.1:{port}", timeout_s=5) as c:
        with pytest.raises(coevo_client.Unavailable):
            c.experiments()
        with pytest.raises(coevo_client.Unavailable):
            c.wait_ready(0.3)


def test_imported_from_the_installed_package():
    """The package under test is an installed one, with its generated modules inside it."""
    package = Path(coevo_client.__file__).resolve().parent
    assert not package.is_relative_to(REPO / "clients"), f"coevo_client imported from the source tree: {package}"
    assert package.parent.name in ("site-packages", "dist-packages"), package
    from coevo_client.v1 import experiment_pb2, service_pb2, service_pb2_grpc
    for module in (experiment_pb2, service_pb2, service_pb2_grpc):
        assert Path(module.__file__).resolve().parent == package / "v1", module.__file__
    assert pb.ExperimentSpec is experiment_pb2.ExperimentSpec
    assert "coevo" not in sys.modules and "coevo.v1" not in sys.modules  # no top-level package of stubs


def _example(name, server, tmp_path, *args):
    """Runs a copy of the example from outside the repository, with this interpreter: it imports
    the installed package."""
    script = tmp_path / name
    shutil.copy(EXAMPLES / name, script)
    return subprocess.run([sys.executable, str(script), "--server", server.target, *args],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)


def test_example_coevolve(server, tmp_path):
    done = _example("coevolve.py", server, tmp_path, "--generations", "2", "--population", "4", "--batch", "3")
    assert done.returncode == 0, done.stdout + done.stderr
    assert len(re.findall(r"^generation \d+ (configuration|controllers):", done.stdout, re.M)) == 4
    assert re.search(r"COMPLETED: 16 evaluations, best [0-9.]+ cm", done.stdout), done.stdout


def test_example_optuna(server, tmp_path):
    done = _example("optuna_controller.py", server, tmp_path, "--trials", "6")
    assert done.returncode == 0, done.stdout + done.stderr
    assert re.search(r"^6 trials of 32 weights on worm5 .*best -?[0-9.]+ cm", done.stdout, re.M), done.stdout


def test_numpy_genomes(make_experiment):
    """Genomes read out of tasks as arrays and sent back in as arrays are the same pairs."""
    exp = make_experiment(CONTROLLERS_SPEC)
    tasks = exp.ask("controllers", 4, client_key="np")
    w = tasks.weights()
    assert w.shape == (4, 32) and w.dtype.name == "float64"
    pairs = [coevo_client.pair(motions=m, weights=row, hidden_size=t.pair.controller.hidden_size)
             for t, m, row in zip(tasks, tasks.motions(), w)]
    assert pairs == [t.pair for t in tasks]
    distances = coevo_client.distances(exp.evaluate(pairs))
    assert distances.tolist() == coevo_client.distances(exp.evaluate(tasks)).tolist()
    r = exp.tell(zip(tasks, distances))  # NumPy scalars as the told values
    assert (r.accepted, r.duplicates) == (4, 0)


# -- external populations: the client's own optimizer --------------------------------------------

# The controllers proposed by the client (Propose), the motion sequences by the server's GA.
EXTERNAL_SPEC = {
    "robot": "worm5",
    "generations": 2,
    "seed": 5,
    "physics": {"control_steps": 20},
    "configuration_ga": {"population_size": 4},
    "controller_optimizer": "CONTROLLER_OPTIMIZER_EXTERNAL",
    "external_controllers": {"population_size": 4},
}


def test_propose_then_read_back_the_credited_fitness(make_experiment):
    exp = make_experiment(EXTERNAL_SPEC)
    (awaited,) = exp.awaiting
    assert (awaited.population, awaited.generation, awaited.count, awaited.missing, awaited.genome_length) == (
        pb.POPULATION_CONTROLLERS, 0, 4, 4, 32)
    assert not exp.ask_pairs(8)  # nothing to evaluate before the genomes
    rng = np.random.default_rng(3)
    weights = rng.uniform(-1, 1, size=(4, 32))
    r = exp.propose("controllers", 0, weights)
    assert (r.accepted, r.duplicates) == (4, 0)
    assert not exp.awaiting
    assert (exp.propose("controllers", 0, weights[2:], first_index=2).duplicates) == 2  # idempotent
    with pytest.raises(coevo_client.InvalidArgument) as bad:
        exp.propose("controllers", 0, weights[:, :31])
    assert bad.value.field == "genomes[0].controller.weights"
    assert "expected 32 values, got 31" in bad.value.message
    with pytest.raises(coevo_client.FailedPrecondition) as other:
        exp.propose("configuration", 0, [np.zeros((1, 4))])
    assert other.value.message == "population: POPULATION_CONFIGURATION is not external in this experiment"
    partial = exp.proposal_results("controllers", 0)
    assert not partial.complete and not partial.evaluated.any()
    exp.run(on_progress=lambda p: False)  # the server evaluates the pairs
    results = exp.wait_for_results("controllers", 0, timeout_s=60)
    assert results.complete and results.generation == 0
    assert results.fitness.shape == (4,) and results.fitness.dtype.name == "float64"
    assert results.evaluated.all()
    # The generation's row is made of those credits.
    rows = [row for row in exp.history() if row.population == pb.POPULATION_CONTROLLERS]
    assert rows[0].best == results.fitness[~results.failed].max()
    (next_generation,) = exp.awaiting
    assert next_generation.generation == 1


def test_example_optuna_population_twice_gives_the_same_history(server, tmp_path):
    """Optuna's ask/tell (a seeded TPE sampler) drives the controllers, the server's GA the motion
    sequences: the experiment completes, and the same seeds give the same history."""
    histories = []
    for run in ("a", "b"):
        out = tmp_path / f"history-{run}.json"
        done = _example("optuna_population.py", server, tmp_path, "--generations", "3", "--population", "4",
                        "--steps", "20", "--seed", "3", "--sampler-seed", "5", "--history-out", str(out))
        assert done.returncode == 0, done.stdout + done.stderr
        assert len(re.findall(r"^generation \d: best -?[0-9.]+ cm", done.stdout, re.M)) == 3, done.stdout
        assert re.search(r"^\S+ COMPLETED: 24 evaluations", done.stdout, re.M), done.stdout
        histories.append(json.loads(out.read_text()))
    assert len(histories[0]) == 6  # 3 generations x 2 populations
    assert histories[0] == histories[1]
