"""The Python client of the coevo ask/tell service (proto/coevo/v1/service.proto).

One method per RPC, as the C++ client (clients/cpp/client.h) has; errors raised as the
CoevoError subclass of their status code, with the server's message unchanged.
"""
import re

import grpc
from google.protobuf import json_format
from google.protobuf.message import Message

from . import errors
from ._stubs import experiment_pb2, optimizer_pb2, robot_pb2, service_pb2, service_pb2_grpc, sim_pb2

_TERMINAL = (experiment_pb2.COMPLETED, experiment_pb2.FAILED, experiment_pb2.CANCELLED)

_POPULATIONS = {
    "configuration": optimizer_pb2.POPULATION_CONFIGURATION,
    "configurations": optimizer_pb2.POPULATION_CONFIGURATION,
    "motions": optimizer_pb2.POPULATION_CONFIGURATION,
    "controller": optimizer_pb2.POPULATION_CONTROLLERS,
    "controllers": optimizer_pb2.POPULATION_CONTROLLERS,
}


def _parse_error_field(error, prefix):
    """The field a json_format.ParseError is about, as the server would name it."""
    text = str(error)
    m = re.search(r'no field named "([^"]+)" at "([^"]+)"', text)
    if m:
        path = m.group(2).split(".", 1)[1:]  # drop the root message's name
        return ".".join([p for p in [prefix] + path + [m.group(1)] if p])
    m = re.search(r"Failed to parse (\w+) field", text)
    if m:
        return ".".join(p for p in (prefix, m.group(1)) if p)
    return prefix or "message"


def to_message(value, cls, name=""):
    """`value` as a message of type `cls`: the message itself, or a dict in proto JSON form
    parsed with json_format.ParseDict (field names as in the .proto or in lowerCamelCase, enums
    by name). A dict that does not parse raises InvalidArgument naming the field, prefixed
    with `name` ("spec.robt: ...")."""
    if isinstance(value, cls):
        return value
    if isinstance(value, dict):
        try:
            return json_format.ParseDict(value, cls())
        except json_format.ParseError as e:
            raise errors.InvalidArgument(f"{_parse_error_field(e, name)}: {e}") from e
    if isinstance(value, Message):
        raise TypeError(f"expected a {cls.DESCRIPTOR.full_name} or a dict, got a {value.DESCRIPTOR.full_name}")
    raise TypeError(f"expected a {cls.DESCRIPTOR.full_name} or a dict, got {type(value).__name__}")


def population_of(value):
    """A Population number from the enum value, its name ("POPULATION_CONTROLLERS") or a short
    name ("controllers", "configuration")."""
    if isinstance(value, int):
        return value
    if isinstance(value, str):
        key = value.strip()
        if key.lower() in _POPULATIONS:
            return _POPULATIONS[key.lower()]
        try:
            return optimizer_pb2.Population.Value(key.upper())
        except ValueError:
            pass
    raise errors.InvalidArgument(f"population: unknown population {value!r} "
                                 "(use 'controllers', 'configuration' or a Population value)")


def _pair_of(value):
    if isinstance(value, service_pb2.PairTask):
        return value.pair
    return to_message(value, sim_pb2.EvaluationPair)


def _fitness_of(item):
    if isinstance(item, service_pb2.PairFitness):
        return item
    if isinstance(item, dict):
        return to_message(item, service_pb2.PairFitness)
    if isinstance(item, (tuple, list)) and len(item) in (2, 3):
        pair_id, value = item[0], item[1]
        failed = bool(item[2]) if len(item) == 3 else False
        if isinstance(pair_id, service_pb2.PairTask):
            pair_id = pair_id.id
        if isinstance(value, sim_pb2.Evaluation):
            failed = failed or value.failed
            value = value.distance_cm
        return service_pb2.PairFitness(id=int(pair_id), distance_cm=float(value), failed=failed)
    raise TypeError("a result is a PairFitness, a dict, or a tuple (id, distance_cm[, failed]); "
                    f"got {item!r}")


def _varint(n):
    out = bytearray()
    while True:
        byte = n & 0x7F
        n >>= 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


class Tasks(list):
    """The PairTasks of an Ask, a list; `state` is the experiment's state the server reported
    with it (an empty list with a RUNNING state: the rest of the generation is held by others,
    ask again later)."""

    def __init__(self, tasks, state):
        super().__init__(tasks)
        self.state = state

    @property
    def done(self):
        return self.state in _TERMINAL


class Client:
    """A connection to a coevo server.

    `target` as gRPC takes it ("127.0.0.1:50051", "dns:///host:port"); `timeout_s` is the
    deadline of every unary call (streams have none). Use it as a context manager, or call
    close()."""

    def __init__(self, target, timeout_s=30, channel=None, options=None):
        self.target = target
        self.timeout_s = timeout_s
        channel_options = [
            ("grpc.max_receive_message_length", 64 << 20),
            ("grpc.max_send_message_length", 64 << 20),
        ] + list(options or [])
        self._channel = channel if channel is not None else grpc.insecure_channel(target, options=channel_options)
        self._stub = service_pb2_grpc.CoevoServiceStub(self._channel)

    # -- plumbing ----------------------------------------------------------------------------

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def wait_ready(self, timeout_s=10):
        """Blocks until the channel is connected; raises Unavailable after `timeout_s`."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout_s)
        except grpc.FutureTimeoutError as e:
            raise errors.Unavailable(f"no coevo server at {self.target} after {timeout_s} s") from e
        return self

    _HEALTH_STATUS = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}

    def health(self, service=""):
        """The server's answer to grpc.health.v1.Health/Check for `service` ("" is the server,
        "coevo.v1.CoevoService" the API): "SERVING", "NOT_SERVING", ... (The two tiny messages
        are encoded by hand: Debian's python3-grpcio ships no grpc_health module.)"""
        name = service.encode()
        request = (b"\x0a" + _varint(len(name)) + name) if name else b""
        reply = self._call(self._channel.unary_unary("/grpc.health.v1.Health/Check"), request)
        status = 0
        if len(reply) >= 2 and reply[0] == 0x08:
            status = reply[1]
        return self._HEALTH_STATUS.get(status, str(status))

    def _call(self, rpc, request, timeout_s=None):
        """Every unary call goes through here: `rpc` is a CoevoService method's name ("Tell") or
        a multi-callable of the channel; the deadline is `timeout_s`, else the client's; a
        grpc.RpcError is raised as its CoevoError (errors.from_rpc_error)."""
        method = getattr(self._stub, rpc) if isinstance(rpc, str) else rpc
        try:
            return method(request, timeout=self.timeout_s if timeout_s is None else timeout_s)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e) from None

    def _stream(self, name, request):
        call = getattr(self._stub, name)(request)
        try:
            for item in call:
                yield item
        except grpc.RpcError as e:
            if e.code() == grpc.StatusCode.CANCELLED and call.cancelled():
                return
            raise errors.from_rpc_error(e) from None
        finally:
            call.cancel()  # a generator closed early stops the stream (no-op once it ended)

    # -- experiments -------------------------------------------------------------------------

    def create_experiment(self, spec):
        """Creates an experiment from an ExperimentSpec or a dict such as
        {"robot": "worm5", "generations": 3}; returns its Experiment (state CREATED)."""
        request = service_pb2.CreateExperimentRequest(spec=to_message(spec, experiment_pb2.ExperimentSpec, "spec"))
        return Experiment(self, self._call("CreateExperiment", request))

    def experiment(self, experiment_id, include_history=False):
        """The experiment `experiment_id`; NotFound if the server has none."""
        request = service_pb2.GetExperimentRequest(experiment_id=experiment_id, include_history=include_history)
        return Experiment(self, self._call("GetExperiment", request))

    def experiments(self):
        """Every experiment the server holds, oldest first."""
        out, token = [], ""
        while True:
            response = self._call("ListExperiments", service_pb2.ListExperimentsRequest(page_token=token))
            out.extend(Experiment(self, e) for e in response.experiments)
            if not response.next_page_token or not response.experiments or response.next_page_token == token:
                return out
            token = response.next_page_token

    def evaluate(self, pairs, robot=None, configuration=None, physics=None, experiment_id=None, timeout_s=None):
        """Simulates `pairs` (EvaluationPairs, PairTasks or dicts) on the server and returns one
        Evaluation per pair, in order. Without `experiment_id`: on the built-in `robot` (default
        worm5) or the inline `configuration` (a Configuration or dict), with `physics` (a
        SimulationParams or dict; unset fields take their defaults)."""
        request = service_pb2.EvaluateRequest(pairs=[_pair_of(p) for p in pairs])
        if experiment_id:
            request.experiment_id = experiment_id
        if robot:
            request.robot = robot
        if configuration is not None:
            request.configuration.CopyFrom(to_message(configuration, robot_pb2.Configuration))
        if physics is not None:
            request.physics.CopyFrom(to_message(physics, sim_pb2.SimulationParams))
        return list(self._call("Evaluate", request, timeout_s).evaluations)


class Experiment:
    """One experiment on a server. `message` is the last coevo.v1.Experiment the server sent
    (refresh() fetches it again); the properties read it."""

    def __init__(self, client, message):
        self.client = client
        self.message = message

    def __repr__(self):
        return (f"Experiment(id={self.id!r}, state={self.state_name}, generation={self.generation}, "
                f"evaluations={self.evaluations}, best_distance_cm={self.best_distance_cm:.3f})")

    # -- what the server last said -----------------------------------------------------------

    @property
    def id(self):
        return self.message.id

    @property
    def state(self):
        """An ExperimentState number: compare with coevo_client.COMPLETED etc."""
        return self.message.state

    @property
    def state_name(self):
        return experiment_pb2.ExperimentState.Name(self.message.state)

    @property
    def done(self):
        """COMPLETED, FAILED or CANCELLED."""
        return self.message.state in _TERMINAL

    @property
    def spec(self):
        """The resolved spec: every default filled in."""
        return self.message.spec

    @property
    def generation(self):
        return self.message.generation

    @property
    def evaluations(self):
        return self.message.evaluations

    @property
    def best_distance_cm(self):
        return self.message.best_distance_cm

    @property
    def status_message(self):
        return self.message.status_message

    def refresh(self, include_history=False):
        """Fetches the experiment again; returns self."""
        self.message = self.client.experiment(self.id, include_history).message
        return self

    # -- ask and tell ------------------------------------------------------------------------

    def _ask(self, rpc, population, count, client_key):
        request = service_pb2.AskRequest(experiment_id=self.id, population=population, count=count,
                                         client_key=client_key or "")
        response = self.client._call(rpc, request)
        self.message.state = response.state
        return Tasks(response.tasks, response.state)

    def ask(self, population, count=1, client_key=None):
        """Up to `count` PairTasks for individuals of `population` ("controllers",
        "configuration" or a Population value). The same `client_key` asking again first gets
        back its own pending tasks; a task not told within its lease_s is offered to others with
        the same id and pair. Returns a Tasks list (empty: retry later, or the experiment ended,
        see its `state`)."""
        return self._ask("Ask", population_of(population), count, client_key)

    def ask_pairs(self, count=1, client_key=None):
        """As ask(), for individuals of either population."""
        return self._ask("AskPairs", optimizer_pb2.POPULATION_UNSPECIFIED, count, client_key)

    def tell(self, results):
        """Reports fitness: PairFitness messages, dicts, or tuples (id, distance_cm[, failed]),
        where id may be the PairTask itself and distance_cm an Evaluation. Idempotent: a result
        told again with the same value is counted in `duplicates`; a different value raises
        FailedPrecondition, a NaN InvalidArgument. Returns the TellResponse (accepted,
        duplicates, experiment) and updates this object's state."""
        if isinstance(results, (service_pb2.PairFitness, dict)):
            results = [results]
        request = service_pb2.TellRequest(experiment_id=self.id, results=[_fitness_of(r) for r in results])
        response = self.client._call("Tell", request)
        self.message = response.experiment
        return response

    def evaluate(self, pairs, timeout_s=None):
        """Simulates `pairs` (PairTasks, EvaluationPairs or dicts) on the server with this
        experiment's robot and physics; one Evaluation per pair, in order. Tells nothing."""
        return self.client.evaluate(pairs, experiment_id=self.id, timeout_s=timeout_s)

    # -- server-driven -----------------------------------------------------------------------

    def run(self, on_progress=None):
        """Has the server drive the experiment (ask, evaluate, tell) and streams its progress:
        `on_progress(progress)` is called with every coevo.v1.Progress (first the experiment,
        then a row per generation and population, then one with done set). If it returns False
        the stream stops there, the run going on on the server. Returns self, refreshed."""
        stream = self.client._stream("Run", service_pb2.RunRequest(experiment_id=self.id))
        try:
            for progress in stream:
                if progress.HasField("experiment"):
                    self.message = progress.experiment
                if on_progress is not None and on_progress(progress) is False:
                    break
        finally:
            stream.close()
        return self.refresh()

    def watch(self):
        """An iterator of coevo.v1.Progress, as run() streams them, without starting a run.
        It ends once the experiment has ended; close it (or break out) to stop early."""
        request = service_pb2.WatchRequest(experiment_id=self.id)
        for progress in self.client._stream("Watch", request):
            if progress.HasField("experiment"):
                self.message = progress.experiment
            yield progress

    # -- results and life cycle --------------------------------------------------------------

    def best(self):
        """The best pair evaluated so far (a coevo.v1.RunBest), or None while none succeeded."""
        response = self.client._call("GetBest", service_pb2.GetBestRequest(experiment_id=self.id))
        return response.best if response.HasField("best") else None

    def history(self):
        """The generation rows so far (coevo.v1.GenerationStats, the rows of `coevo run`'s
        history.csv), configuration and controllers interleaved per generation."""
        self.refresh(include_history=True)
        return list(self.message.history)

    def cancel(self):
        """Cancels the experiment (idempotent); returns self."""
        self.message = self.client._call("CancelExperiment",
                                         service_pb2.CancelExperimentRequest(experiment_id=self.id))
        return self

    def delete(self):
        """Deletes the experiment and its record from the server."""
        self.client._call("DeleteExperiment", service_pb2.DeleteExperimentRequest(experiment_id=self.id))
