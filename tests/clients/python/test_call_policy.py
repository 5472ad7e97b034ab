"""Deadlines and retries of the installed client, against a fake CoevoService in this process
(grpc.server): what the server sees of every call's deadline, what the client raises when one
runs out, which RPCs are retried on UNAVAILABLE and how often. No coevo binary needed."""
import math
import threading
import time
from concurrent import futures

import grpc
import pytest

import coevo_client
from coevo_client import pb
from coevo_client.v1 import service_pb2, service_pb2_grpc

METHODS = service_pb2.DESCRIPTOR.services_by_name["CoevoService"].methods
UNARY = sorted(m.name for m in METHODS if not m.server_streaming)
STREAMS = sorted(m.name for m in METHODS if m.server_streaming)


class FakeService(service_pb2_grpc.CoevoServiceServicer):
    """Answers every RPC with an almost empty response; records each call's time remaining;
    `fail[name] = (code, n)` aborts the next n calls of `name` with `code`; `delay_s[name]`
    sleeps before answering."""

    def __init__(self):
        self.lock = threading.Lock()
        self.calls = {}
        self.remaining = {}
        self.fail = {}
        self.delay_s = {}

    def handle(self, name, context):
        with self.lock:
            self.calls[name] = self.calls.get(name, 0) + 1
            remaining = context.time_remaining()
            self.remaining[name] = None if remaining is None or remaining > 1e9 else remaining  # None: no deadline
            code, times = self.fail.get(name, (None, 0))
            if times:
                self.fail[name] = (code, times - 1)
        time.sleep(self.delay_s.get(name, 0))
        if times:
            context.abort(code, f"{name}: refused by the fake server")


def _unary(name, response):
    def method(self, request, context):
        self.handle(name, context)
        return response()
    return method


def _stream(name):
    def method(self, request, context):
        self.handle(name, context)
        yield pb.Progress(experiment=pb.Experiment(id="exp-1", state=pb.COMPLETED), done=True)
    return method


_RESPONSES = {
    "CreateExperiment": lambda: pb.Experiment(id="exp-1"),
    "GetExperiment": lambda: pb.Experiment(id="exp-1", state=pb.COMPLETED),
    "Tell": lambda: pb.TellResponse(accepted=1, experiment=pb.Experiment(id="exp-1")),
}
for _m in METHODS:
    if _m.server_streaming:
        setattr(FakeService, _m.name, _stream(_m.name))
    else:
        _cls = getattr(pb, _m.output_type.name)
        setattr(FakeService, _m.name, _unary(_m.name, _RESPONSES.get(_m.name, _cls)))


@pytest.fixture
def fake():
    service = FakeService()
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=8))
    service_pb2_grpc.add_CoevoServiceServicer_to_server(service, server)
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    service.target = f"127.0.0.1:{port}"
    yield service
    server.stop(grace=None)


def _near(remaining, timeout_s):
    """A deadline of `timeout_s` as the server sees it (gRPC rounds the timeout it sends up)."""
    return remaining is not None and timeout_s - 2 < remaining <= timeout_s * 1.01 + 0.1


def _every_call(client):
    """Calls every RPC once through the public methods; returns the names called."""
    exp = client.create_experiment({"robot": "worm5"})
    client.experiment("exp-1")
    client.experiments()
    client.evaluate([{}], robot="worm5")
    exp.ask("controllers", 1)
    exp.ask_pairs(1)
    exp.tell([(1, 1.0)])
    exp.best()
    exp.proposal_results("controllers", 0)
    exp.propose("controllers", 0, [[0.0] * 32])
    exp.cancel()
    exp.delete()
    return exp


def test_every_unary_call_has_the_default_deadline(fake):
    with coevo_client.Client(fake.target, timeout_s=7) as client:
        _every_call(client)
    assert sorted(fake.calls) == UNARY and set(fake.calls.values()) == {1}
    for name in UNARY:
        assert _near(fake.remaining[name], 7), (name, fake.remaining[name])


def test_a_call_overrides_the_deadline(fake):
    with coevo_client.Client(fake.target, timeout_s=7) as client:
        exp = client.experiment("exp-1", timeout_s=2)
        assert _near(fake.remaining["GetExperiment"], 2)
        exp.tell([(1, 1.0)], timeout_s=math.inf)  # no deadline
        assert fake.remaining["Tell"] is None
        client.evaluate([{}], timeout_s=120)
        assert _near(fake.remaining["Evaluate"], 120)
    with coevo_client.Client(fake.target, timeout_s=None) as client:  # no default deadline
        client.experiments()
        assert fake.remaining["ListExperiments"] is None
        client.experiments(timeout_s=3)
        assert _near(fake.remaining["ListExperiments"], 3)


def test_streams_have_no_deadline_unless_asked(fake):
    with coevo_client.Client(fake.target, timeout_s=7) as client:
        exp = coevo_client.Experiment(client, pb.Experiment(id="exp-1"))
        assert list(exp.watch())[-1].done
        assert fake.remaining["Watch"] is None
        list(exp.watch(timeout_s=3))
        assert _near(fake.remaining["Watch"], 3)
        assert exp.run().state == coevo_client.COMPLETED
        assert fake.remaining["Run"] is None
    with coevo_client.Client(fake.target, stream_timeout_s=4) as client:
        coevo_client.Experiment(client, pb.Experiment(id="exp-1")).run()
        assert _near(fake.remaining["Run"], 4)


def test_deadline_exceeded(fake):
    fake.delay_s["GetExperiment"] = 1.0
    with coevo_client.Client(fake.target, timeout_s=0.2) as client:
        start = time.monotonic()
        with pytest.raises(coevo_client.DeadlineExceeded) as e:
            client.experiment("exp-1")
        assert time.monotonic() - start < 0.9
        assert e.value.code == grpc.StatusCode.DEADLINE_EXCEEDED and isinstance(e.value, TimeoutError)
        assert client.experiment("exp-1", timeout_s=10).id == "exp-1"
    assert fake.calls["GetExperiment"] == 2  # a deadline is never retried


# -- retries ---------------------------------------------------------------------------------------

NOT_RETRIED = sorted(set(UNARY + STREAMS) - coevo_client.RETRYABLE)


def _call(client, name):
    exp = coevo_client.Experiment(client, pb.Experiment(id="exp-1"))
    calls = {
        "CreateExperiment": lambda: client.create_experiment({}),
        "GetExperiment": lambda: client.experiment("exp-1"),
        "ListExperiments": client.experiments,
        "CancelExperiment": exp.cancel,
        "DeleteExperiment": exp.delete,
        "Ask": lambda: exp.ask("controllers", 1),
        "AskPairs": lambda: exp.ask_pairs(1, client_key="k"),
        "Tell": lambda: exp.tell([(1, 1.0)]),
        "Evaluate": lambda: client.evaluate([{}]),
        "Run": exp.run,
        "Watch": lambda: list(exp.watch()),
        "GetBest": exp.best,
        "Propose": lambda: exp.propose("controllers", 0, [[0.0] * 32]),
        "GetProposalResults": lambda: exp.proposal_results("controllers", 0),
    }
    assert sorted(calls) == sorted(UNARY + STREAMS)
    return calls[name]()


def test_which_rpcs_are_retried():
    assert NOT_RETRIED == ["CreateExperiment", "DeleteExperiment"]
    assert coevo_client.RETRYABLE <= set(UNARY + STREAMS)


@pytest.mark.parametrize("name", sorted(coevo_client.RETRYABLE))
def test_unavailable_is_retried(fake, name):
    fake.fail[name] = (grpc.StatusCode.UNAVAILABLE, 2)
    with coevo_client.Client(fake.target, timeout_s=10) as client:
        _call(client, name)  # succeeds on the third attempt
    assert fake.calls[name] == 3


@pytest.mark.parametrize("name", NOT_RETRIED)
def test_unavailable_is_not_retried_where_a_repeat_could_differ(fake, name):
    fake.fail[name] = (grpc.StatusCode.UNAVAILABLE, 1)
    with coevo_client.Client(fake.target, timeout_s=10) as client:
        with pytest.raises(coevo_client.Unavailable) as e:
            _call(client, name)
        assert "refused by the fake server" in str(e.value)
        _call(client, name)  # the next call is fine
    assert fake.calls[name] == 2


def test_retries_back_off_then_give_up(fake):
    fake.fail["Tell"] = (grpc.StatusCode.UNAVAILABLE, 100)
    policy = coevo_client.RetryPolicy(max_attempts=4, initial_backoff_s=0.2, max_backoff_s=0.2)
    with coevo_client.Client(fake.target, timeout_s=10, retry=policy) as client:
        start = time.monotonic()
        with pytest.raises(coevo_client.Unavailable):
            _call(client, "Tell")
        took = time.monotonic() - start
    assert fake.calls["Tell"] == 4
    assert took < 5  # three backoffs of at most 0.2 s each, with gRPC's jitter, plus the calls


def test_other_codes_and_no_policy_are_not_retried(fake):
    fake.fail["GetBest"] = (grpc.StatusCode.NOT_FOUND, 1)
    fake.fail["Tell"] = (grpc.StatusCode.UNAVAILABLE, 1)
    with coevo_client.Client(fake.target) as client:
        with pytest.raises(coevo_client.NotFound):
            _call(client, "GetBest")
    with coevo_client.Client(fake.target, retry=None) as client:
        with pytest.raises(coevo_client.Unavailable):
            _call(client, "Tell")
    assert fake.calls == {"GetBest": 1, "Tell": 1}
    with pytest.raises(ValueError):
        coevo_client.Client(fake.target, retry=coevo_client.RetryPolicy(max_attempts=9))


def test_wait_for_ready_waits_for_a_server():
    """Without wait_for_ready a call to an address where nothing listens fails at once; with it,
    the call waits and succeeds once a server is there."""
    service = FakeService()
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=2))
    service_pb2_grpc.add_CoevoServiceServicer_to_server(service, server)
    port = server.add_insecure_port("127.0.0.1:0")  # reserved, not yet serving
    with coevo_client.Client(f"127.0.0.1:{port}", timeout_s=10, wait_for_ready=True) as client:
        threading.Timer(0.5, server.start).start()
        start = time.monotonic()
        assert client.experiment("exp-1").id == "exp-1"
        assert 0.4 < time.monotonic() - start < 10
    server.stop(grace=None)
