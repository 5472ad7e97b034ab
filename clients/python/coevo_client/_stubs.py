"""Finds the Python modules the build generates from proto/coevo/v1 (package ``coevo.v1``).

The directory is taken from the environment variable COEVO_PYTHON_STUBS; unset, it is
<repo>/build/python, where the CMake target ``coevo_python_stubs`` writes them. It is put at
the front of sys.path once, at import.
"""
import os
import sys
from pathlib import Path

ENV_VAR = "COEVO_PYTHON_STUBS"
_REPO = Path(__file__).resolve().parents[3]
DEFAULT_DIR = _REPO / "build" / "python"


def stubs_dir() -> Path:
    value = os.environ.get(ENV_VAR)
    return Path(value) if value else DEFAULT_DIR


def _load():
    directory = str(stubs_dir())
    if directory not in sys.path:
        sys.path.insert(0, directory)
    try:
        from coevo.v1 import (experiment_pb2, optimizer_pb2, robot_pb2, service_pb2,  # noqa: F401
                              service_pb2_grpc, sim_pb2)
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError(
            f"coevo_client: the generated modules coevo.v1.*_pb2 are not in {directory} ({e}). "
            f"Build them with `ninja -C build coevo_python_stubs` (needs grpc_python_plugin, "
            f"Debian's protobuf-compiler-grpc) or point {ENV_VAR} at the directory that holds "
            f"coevo/v1/service_pb2.py.") from e
    return robot_pb2, sim_pb2, optimizer_pb2, experiment_pb2, service_pb2, service_pb2_grpc


robot_pb2, sim_pb2, optimizer_pb2, experiment_pb2, service_pb2, service_pb2_grpc = _load()
