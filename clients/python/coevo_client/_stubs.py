"""The Python modules of proto/coevo/v1, generated into this package (coevo_client.v1) when it
was built (setup.py). Running from a source tree that was never built finds none."""
try:
    from .v1 import (experiment_pb2, optimizer_pb2, robot_pb2, service_pb2,  # noqa: F401
                     service_pb2_grpc, sim_pb2)
except ImportError as e:  # pragma: no cover - a source tree, not an installed package
    raise ImportError(
        f"coevo_client: the generated modules coevo_client.v1.*_pb2 are missing ({e}): install the "
        "package (pip install --no-build-isolation ./clients/python, see clients/python/README.md) "
        "rather than importing it from the source tree") from e

__all__ = ["robot_pb2", "sim_pb2", "optimizer_pb2", "experiment_pb2", "service_pb2", "service_pb2_grpc"]
