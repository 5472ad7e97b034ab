"""The type hints hold: the installed package (found through its py.typed marker) and the
examples pass mypy --strict with clients/python/pyproject.toml's [tool.mypy] (Debian's
python3-mypy; skipped where it is missing)."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy", reason="no mypy (Debian: python3-mypy)")

REPO = Path(__file__).resolve().parents[3]
CONFIG = REPO / "clients" / "python" / "pyproject.toml"
EXAMPLES = sorted(str(p) for p in (REPO / "clients" / "python" / "examples").glob("*.py"))


@pytest.mark.parametrize("what", [["-p", "coevo_client"], EXAMPLES], ids=["installed package", "examples"])
def test_mypy_strict(what, tmp_path):
    done = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(CONFIG), "--cache-dir",
                           str(tmp_path / "cache"), *what], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith("Success: no issues found"), done.stdout
