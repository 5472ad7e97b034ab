"""The type hints hold: the installed package (found through its py.typed marker) and the
examples pass mypy --strict with clients/python/pyproject.toml's [tool.mypy] (Debian's
python3-mypy, which scripts/setup.sh installs: without it the tests fail at the import)."""
import subprocess
import sys
from pathlib import Path

import pytest

import mypy  # noqa: F401  (Debian: python3-mypy)

REPO = Path(__file__).resolve().parents[3]
CONFIG = REPO / "clients" / "python" / "pyproject.toml"
EXAMPLES = sorted(str(p) for p in (REPO / "clients" / "python" / "examples").glob("*.py"))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One mypy cache for both runs: the second reuses what the first read of NumPy's stubs."""
    return tmp_path_factory.mktemp("mypy")


@pytest.mark.parametrize("what", [["-p", "coevo_client"], EXAMPLES], ids=["installed package", "examples"])
def test_mypy_strict(what, cache):
    done = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(CONFIG), "--cache-dir",
                           str(cache / "cache"), *what], cwd=cache, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith("Success: no issues found"), done.stdout
