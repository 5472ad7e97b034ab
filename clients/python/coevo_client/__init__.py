"""coevo_client: the Python client of the coevo ask/tell service.

    from coevo_client import Client
    with Client("127.0.0.1:50051") as c:
        exp = c.create_experiment({"robot": "worm5", "generations": 3})
        exp.run(on_progress=print)

Genomes go in and come out as NumPy arrays too: coevo_client.weights(task), motion_array(task),
Tasks.weights(), pair(weights=..., motions=...) (genomes.py).

The protobuf modules of the protos (package coevo.v1) are generated into the subpackage
coevo_client.v1 when the package is built: `pip install ./clients/python` (see its README).
"""
from . import pb
from .client import (RETRYABLE, Client, Experiment, ProposalResults, RetryPolicy, Tasks, population_of,
                     to_message)
from .errors import (CoevoError, DeadlineExceeded, FailedPrecondition, InvalidArgument, NotFound,
                     PermissionDenied, ResourceExhausted, Unauthenticated, Unavailable)
from .genomes import MOTION_DTYPE, controller, distances, motion_array, motions, pair, weights

# The experiment states and populations, for comparisons: exp.state == coevo_client.COMPLETED.
CREATED = pb.CREATED
RUNNING = pb.RUNNING
PAUSED = pb.PAUSED
COMPLETED = pb.COMPLETED
FAILED = pb.FAILED
CANCELLED = pb.CANCELLED
CONFIGURATION = pb.POPULATION_CONFIGURATION
CONTROLLERS = pb.POPULATION_CONTROLLERS

__all__ = [
    "Client", "Experiment", "Tasks", "ProposalResults", "RetryPolicy", "RETRYABLE", "pb", "to_message", "population_of",
    "MOTION_DTYPE", "weights", "motion_array", "controller", "motions", "pair", "distances",
    "CoevoError", "InvalidArgument", "NotFound", "FailedPrecondition", "ResourceExhausted", "Unavailable",
    "DeadlineExceeded", "Unauthenticated", "PermissionDenied",
    "CREATED", "RUNNING", "PAUSED", "COMPLETED", "FAILED", "CANCELLED", "CONFIGURATION", "CONTROLLERS",
]
