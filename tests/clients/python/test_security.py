"""The installed client against a `coevo serve` with TLS and tokens (docs/SERVICE.md, "Security"):
a CA and a server certificate made with openssl for this run, two tokens, and what each client
may do with an experiment the other created."""
import signal
import subprocess

import pytest

import coevo_client
from test_client import CONTROLLERS_SPEC, _example, _start_server

ALICE = "alice-0123456789abcdef0123456789"
BOB = "bob-0123456789abcdef0123456789ab"


def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


@pytest.fixture(scope="module")
def secure(tmp_path_factory):
    """A server on 127.0.0.1 with TLS (a throwaway CA) and the tokens of alice and bob."""
    d = tmp_path_factory.mktemp("pki")
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    _openssl("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.crt", "-days", "2", "-subj", "/CN=test CA", cwd=d)
    _openssl("req", *ec, "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost", cwd=d)
    (d / "san.ext").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    _openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.crt", "-CAkey", "ca.key", "-CAcreateserial",
             "-days", "2", "-extfile", "san.ext", "-out", "server.crt", cwd=d)
    (d / "server.key").chmod(0o600)
    tokens = d / "tokens"
    tokens.write_text(f"# name token\nalice {ALICE}\nbob {BOB}\n")
    tokens.chmod(0o600)
    server = _start_server(d / "coevo.db", "--tls-cert", str(d / "server.crt"), "--tls-key", str(d / "server.key"),
                           "--tokens", str(tokens))
    yield server, (d / "ca.crt").read_bytes(), d
    server.process.send_signal(signal.SIGTERM)
    assert server.process.wait(timeout=20) == 0


def test_tls_and_tokens(secure):
    server, ca, _ = secure
    with coevo_client.Client(server.target, root_certificates=ca, token=ALICE) as alice, \
            coevo_client.Client(server.target, root_certificates=ca, token=BOB) as bob:
        exp = alice.create_experiment(CONTROLLERS_SPEC)
        assert exp.owner == "alice"
        tasks = exp.ask("controllers", 2, client_key="alice")
        assert len(tasks) == 2
        # Bob reads it, but may not tell, ask, cancel or delete it.
        theirs = bob.experiment(exp.id)
        assert theirs.owner == "alice" and exp.id in [e.id for e in bob.experiments()]
        with pytest.raises(coevo_client.PermissionDenied) as denied:
            theirs.tell([(t.id, 1.0) for t in tasks])
        assert denied.value.field == "experiment_id" and "owned by alice" in str(denied.value)
        for refused in (lambda: theirs.ask("controllers", 1), theirs.cancel, theirs.delete):
            with pytest.raises(coevo_client.PermissionDenied):
                refused()
        # Alice may.
        assert exp.tell([(t.id, 1.0) for t in tasks]).accepted == 2
        exp.delete()


def test_without_a_token_or_the_ca_a_call_is_refused(secure):
    server, ca, _ = secure
    with coevo_client.Client(server.target, root_certificates=ca, retry=None) as anonymous:
        with pytest.raises(coevo_client.Unauthenticated) as e:
            anonymous.experiments()
        assert e.value.field == "authorization"
        assert anonymous.health() == "SERVING"  # probes need no token
    with coevo_client.Client(server.target, root_certificates=ca, token="wrong-0123456789abcdef", retry=None) as c:
        with pytest.raises(coevo_client.Unauthenticated):
            c.experiments()
    # TLS trusting the system's CAs only, or plaintext: no connection.
    for kwargs in ({"tls": True}, {}):
        with coevo_client.Client(server.target, token=ALICE, timeout_s=5, retry=None, **kwargs) as c:
            with pytest.raises(coevo_client.Unavailable):
                c.experiments()
    with pytest.raises(coevo_client.InvalidArgument):
        coevo_client.Client(server.target, token="two words")


def test_the_optuna_example_over_tls_with_a_token(secure, tmp_path):
    """The embedding example takes the client flags the CLI has (--tls-ca, --token-file)."""
    server, _, pki = secure
    token = tmp_path / "alice.token"
    token.write_text(ALICE + "\n")
    done = _example("optuna_population.py", server, tmp_path, "--generations", "2", "--population", "3",
                    "--steps", "10", "--tls-ca", str(pki / "ca.crt"), "--token-file", str(token))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "COMPLETED" in done.stdout, done.stdout
    refused = _example("optuna_population.py", server, tmp_path, "--tls-ca", str(pki / "ca.crt"))
    assert refused.returncode != 0 and "authorization" in refused.stderr, refused.stdout + refused.stderr
