"""The Python client of the coevo ask/tell service (proto/coevo/v1/service.proto).

Every RPC goes through one generic call, Client._unary (Client._stream for Run and Watch): it
looks the method up in a table built from the service's descriptor, builds the request from
keyword fields, sets the deadline and raises a failure as the CoevoError subclass of its status
code, with the server's message unchanged. The public methods only name the RPC and its fields.
"""
from __future__ import annotations

import json
import math
import re
import time
from dataclasses import dataclass
from typing import (Any, Callable, Dict, Generator, Iterable, Iterator, List, Optional, Sequence, Tuple, Type,
                    TypeVar, Union)

import grpc
import numpy as np
import numpy.typing as npt
from google.protobuf import json_format
from google.protobuf.message import Message

from . import errors, genomes
from ._stubs import experiment_pb2, optimizer_pb2, robot_pb2, service_pb2, sim_pb2

_TERMINAL = (experiment_pb2.COMPLETED, experiment_pb2.FAILED, experiment_pb2.CANCELLED)

_POPULATIONS = {
    "configuration": optimizer_pb2.POPULATION_CONFIGURATION,
    "configurations": optimizer_pb2.POPULATION_CONFIGURATION,
    "motions": optimizer_pb2.POPULATION_CONFIGURATION,
    "controller": optimizer_pb2.POPULATION_CONTROLLERS,
    "controllers": optimizer_pb2.POPULATION_CONTROLLERS,
}

# What the public methods accept (dicts in proto JSON form; NumPy arrays in them are fine).
SpecLike = Union[experiment_pb2.ExperimentSpec, Dict[str, Any]]
PairLike = Union[sim_pb2.EvaluationPair, service_pb2.PairTask, Dict[str, Any]]
ResultLike = Union[service_pb2.PairFitness, Dict[str, Any], Tuple[Any, ...], List[Any]]
PopulationLike = Union[int, str]
M = TypeVar("M")  # a message class


# -- the RPCs --------------------------------------------------------------------------------------

SERVICE = service_pb2.DESCRIPTOR.services_by_name["CoevoService"]


@dataclass(frozen=True)
class Rpc:
    """One method of the service: its path on the wire and its message types."""

    name: str  # "Tell"
    path: str  # "/coevo.v1.CoevoService/Tell"
    request_type: Any  # a message class, or bytes (sent as is)
    response_type: Any
    streaming: bool  # server streaming (Run, Watch)


def _message_class(descriptor: Any) -> Any:
    module = {m.DESCRIPTOR.name: m for m in (robot_pb2, sim_pb2, optimizer_pb2, experiment_pb2, service_pb2)}
    return getattr(module[descriptor.file.name], descriptor.name)


RPCS: Dict[str, Rpc] = {
    m.name: Rpc(m.name, f"/{SERVICE.full_name}/{m.name}", _message_class(m.input_type),
                _message_class(m.output_type), m.server_streaming)
    for m in SERVICE.methods
}
# The RPCs retried on UNAVAILABLE: those whose repetition cannot do what one call would not
# (docs/SERVICE.md). Reads; Tell, idempotent (the same value again is a duplicate, not a second
# result); Ask and AskPairs (with a client key the repeat gets the same pending pairs back;
# without one, pairs of a reply that was lost come back to anyone once their lease runs out);
# Evaluate (a pure simulation); CancelExperiment (idempotent); Run (starts the server's driver
# once, else watches it) and Watch, while no message has come; Propose (idempotent: the same
# genomes again are duplicates) and GetProposalResults (a read). Not CreateExperiment (a repeat
# would make a second experiment) nor DeleteExperiment (a repeat answers NOT_FOUND).
RETRYABLE = frozenset({"GetExperiment", "ListExperiments", "GetBest", "Ask", "AskPairs", "Tell", "Evaluate",
                       "CancelExperiment", "Run", "Watch", "Propose", "GetProposalResults"})


@dataclass(frozen=True)
class RetryPolicy:
    """Retries with exponential backoff of the RETRYABLE RPCs (and the health check), done by
    gRPC itself from its service-config retry policy: attempt n + 1 waits a random time up to
    min(initial_backoff_s * backoff_multiplier ** (n - 1), max_backoff_s). gRPC caps
    max_attempts at 5 (the first call included). Every attempt stays within the call's one
    deadline."""

    max_attempts: int = 5
    initial_backoff_s: float = 0.1
    max_backoff_s: float = 2.0
    backoff_multiplier: float = 2.0
    status_codes: Tuple[str, ...] = ("UNAVAILABLE",)

    def service_config(self) -> str:
        """The gRPC service config (JSON) that applies this policy."""
        if not 2 <= self.max_attempts <= 5:
            raise ValueError(f"max_attempts: {self.max_attempts} is not in [2, 5] (gRPC's range; retry=None for none)")
        names = [{"service": SERVICE.full_name, "method": m} for m in sorted(RETRYABLE)]
        names.append({"service": "grpc.health.v1.Health", "method": "Check"})
        policy = {
            "maxAttempts": self.max_attempts,
            "initialBackoff": f"{self.initial_backoff_s:.6f}s",
            "maxBackoff": f"{self.max_backoff_s:.6f}s",
            "backoffMultiplier": self.backoff_multiplier,
            "retryableStatusCodes": list(self.status_codes),
        }
        return json.dumps({"methodConfig": [{"name": names, "retryPolicy": policy}]})


# grpc.health.v1.Health/Check, its two tiny messages encoded by hand (Debian's python3-grpcio
# ships no grpc_health module).
HEALTH_CHECK = Rpc("Check", "/grpc.health.v1.Health/Check", bytes, bytes, False)


# -- values to messages ----------------------------------------------------------------------------


def _parse_error_field(error: Exception, prefix: str) -> str:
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


def to_message(value: Any, cls: Type[M], name: str = "") -> M:
    """`value` as a message of type `cls`: the message itself, or a dict in proto JSON form
    parsed with json_format.ParseDict (field names as in the .proto or in lowerCamelCase, enums
    by name; NumPy arrays and scalars anywhere in it are fine, see genomes.plain). A dict that
    does not parse raises InvalidArgument naming the field, prefixed with `name` ("spec.robt:
    ...")."""
    if isinstance(value, cls):
        return value
    if isinstance(value, dict):
        try:
            return json_format.ParseDict(genomes.plain(value), cls())
        except json_format.ParseError as e:
            raise errors.InvalidArgument(f"{_parse_error_field(e, name)}: {e}") from e
    expected: Any = cls
    if isinstance(value, Message):
        raise TypeError(f"expected a {expected.DESCRIPTOR.full_name} or a dict, got a {value.DESCRIPTOR.full_name}")
    raise TypeError(f"expected a {expected.DESCRIPTOR.full_name} or a dict, got {type(value).__name__}")


def population_of(value: PopulationLike) -> int:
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


def _pair_of(value: PairLike) -> sim_pb2.EvaluationPair:
    if isinstance(value, service_pb2.PairTask):
        return value.pair
    return to_message(value, sim_pb2.EvaluationPair)


def _fitness_of(item: ResultLike) -> service_pb2.PairFitness:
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


def _pem(value: Union[bytes, str, None]) -> Optional[bytes]:
    return value.encode() if isinstance(value, str) else value


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte = n & 0x7F
        n >>= 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


class Tasks(List[service_pb2.PairTask]):
    """The PairTasks of an Ask, a list; `state` is the experiment's state the server reported
    with it (an empty list with a RUNNING state: the rest of the generation is held by others,
    ask again later)."""

    def __init__(self, tasks: Iterable[service_pb2.PairTask], state: int):
        super().__init__(tasks)
        self.state = state

    @property
    def done(self) -> bool:
        return self.state in _TERMINAL

    @property
    def ids(self) -> List[int]:
        return [t.id for t in self]

    def weights(self) -> "npt.NDArray[np.float64]":
        """The tasks' controller weights, one row per task: a (len(self), 6 * hidden + 2) float64
        array (0 rows when empty)."""
        if not self:
            return np.empty((0, 0), dtype=np.float64)
        return np.stack([genomes.weights(t) for t in self])

    def motions(self) -> List["npt.NDArray[np.void]"]:
        """The tasks' motion sequences, one MOTION_DTYPE array per task (their lengths differ)."""
        return [genomes.motion_array(t) for t in self]


GenomeLike = Union[optimizer_pb2.Genome, robot_pb2.ControllerGenome, robot_pb2.MotionSequence, npt.ArrayLike]


def _genome_of(value: GenomeLike, population: int, hidden_size: int) -> optimizer_pb2.Genome:
    """A Genome of `population` from a Genome, a ControllerGenome or weights (controllers), a
    MotionSequence or a motion array (configurations; see genomes.motions)."""
    if isinstance(value, optimizer_pb2.Genome):
        return value
    if population == optimizer_pb2.POPULATION_CONTROLLERS:
        if isinstance(value, robot_pb2.ControllerGenome):
            return optimizer_pb2.Genome(controller=value)
        return optimizer_pb2.Genome(controller=genomes.controller(value, hidden_size))
    return optimizer_pb2.Genome(motions=genomes.motions(value))


def _genomes_of(values: Any, population: int, hidden_size: int) -> List[optimizer_pb2.Genome]:
    """The genomes of a Propose: a 2-D array of weights (one row per individual) for the
    controllers, else an iterable of genomes as _genome_of takes them."""
    if population == optimizer_pb2.POPULATION_CONTROLLERS and isinstance(values, np.ndarray):
        if values.ndim != 2:
            raise errors.InvalidArgument(f"genomes: expected a 2-D array (one row of weights per individual), "
                                         f"got shape {values.shape}")
        return [_genome_of(row, population, hidden_size) for row in values]
    return [_genome_of(v, population, hidden_size) for v in values]


class ProposalResults:
    """The credited fitness of each individual of a generation of an external population (a
    GetProposalResultsResponse in `message`): what its optimizer is told. `complete`: every
    pair of the generation is in; `done`: complete, or the experiment has ended (then these are
    all the generation will get, `evaluated` saying which individuals have one)."""

    def __init__(self, message: service_pb2.GetProposalResultsResponse):
        self.message = message

    def __repr__(self) -> str:
        return (f"ProposalResults(generation={self.generation}, complete={self.complete}, "
                f"fitness={self.fitness.tolist()})")

    def __len__(self) -> int:
        return len(self.message.results)

    def __iter__(self) -> Iterator[service_pb2.ProposalResult]:
        return iter(self.message.results)

    @property
    def generation(self) -> int:
        return self.message.generation

    @property
    def complete(self) -> bool:
        return self.message.complete

    @property
    def state(self) -> int:
        return self.message.state

    @property
    def done(self) -> bool:
        return self.message.complete or self.message.state in _TERMINAL

    @property
    def fitness(self) -> "npt.NDArray[np.float64]":
        """Each individual's credited fitness (cm, maximised), a float64 array (0 where failed or
        not evaluated)."""
        return np.array([r.fitness for r in self.message.results], dtype=np.float64)

    @property
    def failed(self) -> "npt.NDArray[np.bool_]":
        return np.array([r.failed for r in self.message.results], dtype=bool)

    @property
    def evaluated(self) -> "npt.NDArray[np.bool_]":
        return np.array([r.evaluated for r in self.message.results], dtype=bool)


# -- the client ------------------------------------------------------------------------------------


class Client:
    """A connection to a coevo server.

    `target` as gRPC takes it ("127.0.0.1:50051", "dns:///host:port"). Security
    (docs/SERVICE.md): `root_certificates` (PEM bytes or str: the CA that signed the server's
    certificate) connects over TLS, as does `tls=True` alone (the system's CAs);
    `certificate_chain` and `private_key` are this client's certificate for a server that asks
    for one (mutual TLS); `token` is sent as "authorization: Bearer TOKEN" with every call, over
    TLS or plaintext (a server on loopback). Without them the channel is plaintext. Deadlines: every unary
    call has `timeout_s` seconds unless the call passes its own `timeout_s`; Run and Watch have
    `stream_timeout_s` (none by default: a run lasts as long as it lasts). A call's
    `timeout_s=math.inf` (or a client's None) means no deadline. `retry`: the RPCs that are safe
    to repeat (RETRYABLE) are retried on UNAVAILABLE with backoff, by gRPC, within their deadline;
    None turns that off. `wait_for_ready`: a call made while the server cannot be reached waits
    for it until its deadline instead of failing at once with UNAVAILABLE. `options` are further
    gRPC channel arguments; `channel`, a channel of your own, takes the place of all three
    (retries then come from its own service config). Use it as a context manager, or call
    close()."""

    def __init__(self, target: str, timeout_s: Optional[float] = 30, channel: Optional[grpc.Channel] = None,
                 options: Optional[Sequence[Tuple[str, Any]]] = None, stream_timeout_s: Optional[float] = None,
                 retry: Optional[RetryPolicy] = RetryPolicy(), wait_for_ready: bool = False, *,
                 root_certificates: Union[bytes, str, None] = None, certificate_chain: Union[bytes, str, None] = None,
                 private_key: Union[bytes, str, None] = None, tls: Optional[bool] = None,
                 token: Optional[str] = None):
        if (certificate_chain is None) != (private_key is None):
            raise errors.InvalidArgument("certificate_chain: comes with private_key (a client certificate and its key)")
        if token is not None and (not token or any(c.isspace() or not c.isprintable() for c in token)):
            raise errors.InvalidArgument("token: must be one word of printable characters")
        self.target = target
        self.tls = bool(tls) or root_certificates is not None or certificate_chain is not None
        self._metadata: Optional[Tuple[Tuple[str, str], ...]] = (
            (("authorization", f"Bearer {token}"),) if token else None)
        self.timeout_s = timeout_s
        self.stream_timeout_s = stream_timeout_s
        self.retry = retry
        self.wait_for_ready = wait_for_ready
        # Sent with every Ask, so that the server never leases pairs this channel could not receive.
        self.max_receive_bytes = 64 << 20
        for key, value in options or ():
            if key == "grpc.max_receive_message_length" and isinstance(value, int) and value > 0:
                self.max_receive_bytes = value
        channel_options: List[Tuple[str, Any]] = [
            ("grpc.max_receive_message_length", self.max_receive_bytes),
            ("grpc.max_send_message_length", 64 << 20),
            ("grpc.service_config_disable_resolution", 1),  # this policy, not one from DNS
        ]
        if retry is not None:
            channel_options += [
                ("grpc.enable_retries", 1),
                ("grpc.service_config", retry.service_config()),
                ("grpc.per_rpc_retry_buffer_size", 64 << 20),  # a large Tell or Evaluate stays retryable
            ]
        channel_options += list(options or [])
        if channel is not None:
            self._channel = channel
        elif self.tls:
            credentials = grpc.ssl_channel_credentials(root_certificates=_pem(root_certificates),
                                                       private_key=_pem(private_key),
                                                       certificate_chain=_pem(certificate_chain))
            self._channel = grpc.secure_channel(target, credentials, options=channel_options)
        else:
            self._channel = grpc.insecure_channel(target, options=channel_options)
        self._callables: Dict[str, Any] = {}

    # -- plumbing ----------------------------------------------------------------------------

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def wait_ready(self, timeout_s: float = 10) -> "Client":
        """Blocks until the channel is connected; raises Unavailable after `timeout_s`."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout_s)
        except grpc.FutureTimeoutError as e:
            raise errors.Unavailable(f"no coevo server at {self.target} after {timeout_s} s") from e
        return self

    _HEALTH_STATUS = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}

    def health(self, service: str = "", timeout_s: Optional[float] = None) -> str:
        """The server's answer to grpc.health.v1.Health/Check for `service` ("" is the server,
        "coevo.v1.CoevoService" the API): "SERVING", "NOT_SERVING", ..."""
        name = service.encode()
        request = (b"\x0a" + _varint(len(name)) + name) if name else b""
        reply = self._unary(HEALTH_CHECK, request, timeout_s=timeout_s)
        status = 0
        if len(reply) >= 2 and reply[0] == 0x08:
            status = reply[1]
        return self._HEALTH_STATUS.get(status, str(status))

    def _callable(self, rpc: Rpc) -> Any:
        """The channel's multi-callable for `rpc`, made once."""
        found = self._callables.get(rpc.path)
        if found is None:
            make = self._channel.unary_stream if rpc.streaming else self._channel.unary_unary
            if rpc.request_type is bytes:
                found = make(rpc.path)
            else:
                found = make(rpc.path, request_serializer=rpc.request_type.SerializeToString,
                             response_deserializer=rpc.response_type.FromString)
            self._callables[rpc.path] = found
        return found

    def _deadline(self, timeout_s: Optional[float], default: Optional[float]) -> Optional[float]:
        value = default if timeout_s is None else timeout_s
        return None if value is None or math.isinf(value) else value

    def _request(self, rpc: Rpc, request: Any, fields: Dict[str, Any]) -> Any:
        if request is None:
            return rpc.request_type(**fields)
        if fields:
            raise TypeError(f"{rpc.name}: a request or its fields, not both")
        return request

    def _unary(self, rpc: Union[str, Rpc], request: Any = None, *, timeout_s: Optional[float] = None,
               **fields: Any) -> Any:
        """The one unary call: `rpc` is a CoevoService method's name ("Tell") or an Rpc; the
        request is `request`, or one built from `fields` (TellRequest(experiment_id=..., ...));
        the deadline is `timeout_s`, else the client's. Returns the response message; a failure
        raises its CoevoError (errors.from_rpc_error)."""
        rpc = RPCS[rpc] if isinstance(rpc, str) else rpc
        if rpc.streaming:
            raise TypeError(f"{rpc.name} streams: use _stream")
        try:
            return self._callable(rpc)(self._request(rpc, request, fields),
                                       timeout=self._deadline(timeout_s, self.timeout_s),
                                       metadata=self._metadata, wait_for_ready=self.wait_for_ready)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e) from None

    def _stream(self, rpc: Union[str, Rpc], request: Any = None, *, timeout_s: Optional[float] = None,
                **fields: Any) -> Generator[Any, None, None]:
        """As _unary, for a server stream: yields its messages; the deadline is `timeout_s`, else
        the client's `stream_timeout_s`. Closing the generator early cancels the stream."""
        rpc = RPCS[rpc] if isinstance(rpc, str) else rpc
        call = self._callable(rpc)(self._request(rpc, request, fields),
                                   timeout=self._deadline(timeout_s, self.stream_timeout_s),
                                   metadata=self._metadata, wait_for_ready=self.wait_for_ready)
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

    def create_experiment(self, spec: SpecLike, timeout_s: Optional[float] = None) -> "Experiment":
        """Creates an experiment from an ExperimentSpec or a dict such as
        {"robot": "worm5", "generations": 3}; returns its Experiment (state CREATED)."""
        spec = to_message(spec, experiment_pb2.ExperimentSpec, "spec")
        return Experiment(self, self._unary("CreateExperiment", spec=spec, timeout_s=timeout_s))

    def experiment(self, experiment_id: str, include_history: bool = False,
                   timeout_s: Optional[float] = None) -> "Experiment":
        """The experiment `experiment_id`; NotFound if the server has none."""
        return Experiment(self, self._unary("GetExperiment", experiment_id=experiment_id,
                                            include_history=include_history, timeout_s=timeout_s))

    def experiments(self, timeout_s: Optional[float] = None) -> List["Experiment"]:
        """Every experiment the server holds, oldest first."""
        out: List["Experiment"] = []
        token = ""
        while True:
            response = self._unary("ListExperiments", page_token=token, timeout_s=timeout_s)
            out.extend(Experiment(self, e) for e in response.experiments)
            if not response.next_page_token or not response.experiments or response.next_page_token == token:
                return out
            token = response.next_page_token

    def evaluate(self, pairs: Iterable[PairLike], robot: Optional[str] = None,
                 configuration: Union[robot_pb2.Configuration, Dict[str, Any], None] = None,
                 physics: Union[sim_pb2.SimulationParams, Dict[str, Any], None] = None,
                 experiment_id: Optional[str] = None, timeout_s: Optional[float] = None) -> List[sim_pb2.Evaluation]:
        """Simulates `pairs` (EvaluationPairs, PairTasks or dicts) on the server and returns one
        Evaluation per pair, in order. Without `experiment_id`: on the built-in `robot` (default
        worm5) or the inline `configuration` (a Configuration or dict), with `physics` (a
        SimulationParams or dict; unset fields take their defaults). With it: on that
        experiment's robot and physics, and the server refuses `robot`, `configuration` or
        `physics` beside it (INVALID_ARGUMENT)."""
        fields: Dict[str, Any] = {"pairs": [_pair_of(p) for p in pairs]}
        if experiment_id:
            fields["experiment_id"] = experiment_id
        if robot:
            fields["robot"] = robot
        if configuration is not None:
            fields["configuration"] = to_message(configuration, robot_pb2.Configuration)
        if physics is not None:
            fields["physics"] = to_message(physics, sim_pb2.SimulationParams)
        return list(self._unary("Evaluate", timeout_s=timeout_s, **fields).evaluations)


class Experiment:
    """One experiment on a server. `message` is the last coevo.v1.Experiment the server sent
    (refresh() fetches it again); the properties read it. Every method takes a `timeout_s` of
    its own (default: the client's)."""

    def __init__(self, client: Client, message: service_pb2.Experiment):
        self.client = client
        self.message = message

    def __repr__(self) -> str:
        return (f"Experiment(id={self.id!r}, state={self.state_name}, generation={self.generation}, "
                f"evaluations={self.evaluations}, best_distance_cm={self.best_distance_cm:.3f})")

    # -- what the server last said -----------------------------------------------------------

    @property
    def id(self) -> str:
        return self.message.id

    @property
    def state(self) -> int:
        """An ExperimentState number: compare with coevo_client.COMPLETED etc."""
        return self.message.state

    @property
    def state_name(self) -> str:
        return experiment_pb2.ExperimentState.Name(self.message.state)

    @property
    def done(self) -> bool:
        """COMPLETED, FAILED or CANCELLED."""
        return self.message.state in _TERMINAL

    @property
    def spec(self) -> experiment_pb2.ExperimentSpec:
        """The resolved spec: every default filled in."""
        return self.message.spec

    @property
    def generation(self) -> int:
        return self.message.generation

    @property
    def evaluations(self) -> int:
        return self.message.evaluations

    @property
    def best_distance_cm(self) -> float:
        return self.message.best_distance_cm

    @property
    def status_message(self) -> str:
        return self.message.status_message

    @property
    def owner(self) -> str:
        """The name of the token that created it ("" if none): only that token may ask, tell,
        run, cancel or delete it on a server with tokens."""
        return self.message.owner

    @property
    def created_unix_s(self) -> float:
        """When the server created it, in seconds since 1970 by the server's clock (0: created
        by a server version before this field). Metadata: no result depends on it."""
        return self.message.created_unix_s

    @property
    def leases(self) -> Dict[str, int]:
        """The pairs handed out and not told yet, by client key ("" for the server's own Run)."""
        return {("" if holder.server else holder.client_key): holder.pairs for holder in self.message.leases}

    def refresh(self, include_history: bool = False, timeout_s: Optional[float] = None) -> "Experiment":
        """Fetches the experiment again; returns self."""
        self.message = self.client.experiment(self.id, include_history, timeout_s).message
        return self

    # -- ask and tell ------------------------------------------------------------------------

    def _ask(self, rpc: str, population: int, count: int, client_key: Optional[str],
             timeout_s: Optional[float]) -> Tasks:
        response = self.client._unary(rpc, experiment_id=self.id, population=population, count=count,
                                      client_key=client_key or "",
                                      max_reply_bytes=min(self.client.max_receive_bytes, 2**32 - 1),
                                      timeout_s=timeout_s)
        self.message.state = response.state
        return Tasks(response.tasks, response.state)

    def ask(self, population: PopulationLike, count: int = 1, client_key: Optional[str] = None,
            timeout_s: Optional[float] = None) -> Tasks:
        """Up to `count` PairTasks for individuals of `population` ("controllers",
        "configuration" or a Population value). The same `client_key` asking again first gets
        back its own pending tasks; a task not told within its lease_s is offered to others with
        the same id and pair. Returns a Tasks list (empty: retry later, or the experiment ended,
        see its `state`)."""
        return self._ask("Ask", population_of(population), count, client_key, timeout_s)

    def ask_pairs(self, count: int = 1, client_key: Optional[str] = None,
                  timeout_s: Optional[float] = None) -> Tasks:
        """As ask(), for individuals of either population."""
        return self._ask("AskPairs", optimizer_pb2.POPULATION_UNSPECIFIED, count, client_key, timeout_s)

    def tell(self, results: Union[ResultLike, Iterable[ResultLike]],
             timeout_s: Optional[float] = None) -> service_pb2.TellResponse:
        """Reports fitness: PairFitness messages, dicts, or tuples (id, distance_cm[, failed]),
        where id may be the PairTask itself and distance_cm an Evaluation. Idempotent: a result
        told again with the same value is counted in `duplicates`; a different value raises
        FailedPrecondition, a NaN InvalidArgument. Returns the TellResponse (accepted,
        duplicates, experiment) and updates this object's state."""
        if isinstance(results, (service_pb2.PairFitness, dict)):
            results = [results]
        response = self.client._unary("Tell", experiment_id=self.id, results=[_fitness_of(r) for r in results],
                                      timeout_s=timeout_s)
        self.message = response.experiment
        return response

    def evaluate(self, pairs: Iterable[PairLike], timeout_s: Optional[float] = None) -> List[sim_pb2.Evaluation]:
        """Simulates `pairs` (PairTasks, EvaluationPairs or dicts) on the server with this
        experiment's robot and physics; one Evaluation per pair, in order. Tells nothing."""
        return self.client.evaluate(pairs, experiment_id=self.id, timeout_s=timeout_s)

    # -- external populations ----------------------------------------------------------------

    @property
    def awaiting(self) -> List[service_pb2.AwaitedProposal]:
        """The external populations whose current generation lacks genomes (AwaitedProposal:
        population, generation, count, missing, genome_length), as the server last said."""
        return list(self.message.awaiting_proposals)

    def propose(self, population: PopulationLike, generation: int, genomes: Any, first_index: int = 0,
                timeout_s: Optional[float] = None) -> service_pb2.ProposeResponse:
        """Proposes the genomes of `generation` of an external population: genomes[i] becomes
        individual first_index + i. Controllers: a 2-D array of weights (one row per individual)
        or ControllerGenomes; configurations: motion arrays (MOTION_DTYPE or (n, 4) rows) or
        MotionSequences; Genome messages for either. Answers once durable; idempotent (the same
        genomes again are counted in `duplicates`), so it is retried like Tell. Refusals name the
        field: InvalidArgument for a wrong length or a value beyond the bound, FailedPrecondition
        for another generation, a genome already proposed differently, or a population that is
        not external. Returns the ProposeResponse and updates this object."""
        number = population_of(population)
        hidden = self.message.spec.hidden_size if self.message.HasField("spec") else 0
        response = self.client._unary("Propose", experiment_id=self.id, population=number, generation=generation,
                                      first_index=first_index, genomes=_genomes_of(genomes, number, hidden),
                                      timeout_s=timeout_s)
        self.message = response.experiment
        return response

    def proposal_results(self, population: PopulationLike, generation: int,
                         timeout_s: Optional[float] = None) -> ProposalResults:
        """The credited fitness of every individual of `generation` (the current one, or the last
        completed) of an external population, as ProposalResults."""
        return ProposalResults(self.client._unary("GetProposalResults", experiment_id=self.id,
                                                  population=population_of(population), generation=generation,
                                                  timeout_s=timeout_s))

    def wait_for_results(self, population: PopulationLike, generation: int, poll_s: float = 0.05,
                         timeout_s: Optional[float] = None) -> ProposalResults:
        """proposal_results() every `poll_s` until they are complete or the experiment has ended
        (ProposalResults.done); DeadlineExceeded after `timeout_s` (None: no limit). The pairs are
        evaluated meanwhile by the server (run()), workers or your own ask/tell loop."""
        start = time.monotonic()
        while True:
            results = self.proposal_results(population, generation)
            if results.done:
                self.message.state = results.message.state
                return results
            if timeout_s is not None and time.monotonic() - start >= timeout_s:
                raise errors.DeadlineExceeded(f"generation {generation}: results not complete after {timeout_s} s")
            time.sleep(poll_s)

    # -- server-driven -----------------------------------------------------------------------

    def run(self, on_progress: Optional[Callable[[service_pb2.Progress], Optional[bool]]] = None,
            timeout_s: Optional[float] = None) -> "Experiment":
        """Has the server drive the experiment (ask, evaluate, tell) and streams its progress:
        `on_progress(progress)` is called with every coevo.v1.Progress (first the experiment,
        then a row per generation and population, then one with done set). If it returns False
        the stream stops there, the run going on on the server. `timeout_s` bounds the stream
        (default: the client's stream_timeout_s, none). Returns self, refreshed."""
        stream = self.client._stream("Run", experiment_id=self.id, timeout_s=timeout_s)
        try:
            for progress in stream:
                if progress.HasField("experiment"):
                    self.message = progress.experiment
                if on_progress is not None and on_progress(progress) is False:
                    break
        finally:
            stream.close()
        return self.refresh()

    def watch(self, timeout_s: Optional[float] = None,
              min_interval_s: float = 0) -> Iterator[service_pb2.Progress]:
        """An iterator of coevo.v1.Progress, as run() streams them, without starting a run.
        It ends once the experiment has ended; close it (or break out) to stop early.
        `min_interval_s` > 0 has the server send rows in batches at most that often, the
        experiment only on the last row of each batch (for a display: cheaper for the server)."""
        for progress in self.client._stream("Watch", experiment_id=self.id, timeout_s=timeout_s,
                                            min_interval_s=min_interval_s):
            if progress.HasField("experiment"):
                self.message = progress.experiment
            yield progress

    # -- results and life cycle --------------------------------------------------------------

    def best(self, timeout_s: Optional[float] = None) -> Optional[experiment_pb2.RunBest]:
        """The best pair evaluated so far (a coevo.v1.RunBest), or None while none succeeded."""
        response = self.client._unary("GetBest", experiment_id=self.id, timeout_s=timeout_s)
        return response.best if response.HasField("best") else None

    def history(self, timeout_s: Optional[float] = None) -> List[optimizer_pb2.GenerationStats]:
        """The generation rows so far (coevo.v1.GenerationStats, the rows of `coevo run`'s
        history.csv), configuration and controllers interleaved per generation."""
        self.refresh(include_history=True, timeout_s=timeout_s)
        return list(self.message.history)

    def cancel(self, timeout_s: Optional[float] = None) -> "Experiment":
        """Cancels the experiment (idempotent); returns self."""
        self.message = self.client._unary("CancelExperiment", experiment_id=self.id, timeout_s=timeout_s)
        return self

    def delete(self, timeout_s: Optional[float] = None) -> None:
        """Deletes the experiment and its record from the server."""
        self.client._unary("DeleteExperiment", experiment_id=self.id, timeout_s=timeout_s)
