"""Genomes as NumPy arrays, both ways.

The controller genome is a vector of `6 * hidden + 2` float64 weights (docs/CONTROLLER.md gives
the layout); a motion sequence is a structured array of MOTION_DTYPE, one row per action
(`code`, `module`, `connector`, `angle_deg`), or any (n, 4) numeric array in that column order.

    w = coevo_client.weights(task)              # float64 array of the task's controller
    m = coevo_client.motion_array(task)         # MOTION_DTYPE array of its motion sequence
    p = coevo_client.pair(weights=w * 0.5, motions=m)
    exp.tell(zip(tasks, distances))             # distances: a NumPy array is fine

Arrays are copies: changing one never changes the message it came from.
"""
from __future__ import annotations

from typing import Any, Iterable, Optional, Union

import numpy as np
import numpy.typing as npt

from . import errors
from ._stubs import experiment_pb2, robot_pb2, service_pb2, sim_pb2

MOTION_DTYPE = np.dtype([("code", np.int32), ("module", np.uint32), ("connector", np.uint32),
                         ("angle_deg", np.float64)])
_MOTION_FIELDS = ("code", "module", "connector", "angle_deg")  # MOTION_DTYPE.names

# What carries a genome: a task, a pair, the best of a run, or the genome message itself.
GenomeCarrier = Union[service_pb2.PairTask, sim_pb2.EvaluationPair, experiment_pb2.RunBest]


def _pair_in(value: Any) -> Optional[sim_pb2.EvaluationPair]:
    if isinstance(value, sim_pb2.EvaluationPair):
        return value
    if isinstance(value, (service_pb2.PairTask, experiment_pb2.RunBest)):
        return value.pair
    return None


def weights(genome: Union[GenomeCarrier, robot_pb2.ControllerGenome]) -> npt.NDArray[np.float64]:
    """The controller weights of a PairTask, EvaluationPair, RunBest or ControllerGenome, as a
    1-D float64 array."""
    pair = _pair_in(genome)
    controller = pair.controller if pair is not None else genome
    if not isinstance(controller, robot_pb2.ControllerGenome):
        raise TypeError(f"weights: expected a PairTask, EvaluationPair, RunBest or ControllerGenome, "
                        f"got {type(genome).__name__}")
    return np.array(controller.weights, dtype=np.float64)


def motion_array(genome: Union[GenomeCarrier, robot_pb2.MotionSequence]) -> npt.NDArray[np.void]:
    """The motion sequence of a PairTask, EvaluationPair, RunBest or MotionSequence, as a
    structured array of MOTION_DTYPE (one row per action)."""
    pair = _pair_in(genome)
    sequence = pair.motions if pair is not None else genome
    if not isinstance(sequence, robot_pb2.MotionSequence):
        raise TypeError(f"motion_array: expected a PairTask, EvaluationPair, RunBest or MotionSequence, "
                        f"got {type(genome).__name__}")
    return np.array([(a.code, a.module, a.connector, a.angle_deg) for a in sequence.actions], dtype=MOTION_DTYPE)


def controller(values: npt.ArrayLike, hidden_size: int = 0) -> robot_pb2.ControllerGenome:
    """A ControllerGenome from a 1-D array-like of weights (hidden_size 0: the paper's 5)."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise errors.InvalidArgument(f"controller.weights: expected a 1-D array, got shape {array.shape}")
    return robot_pb2.ControllerGenome(hidden_size=int(hidden_size), weights=array.tolist())


def motions(actions: Union[robot_pb2.MotionSequence, npt.ArrayLike, None]) -> robot_pb2.MotionSequence:
    """A MotionSequence from a MOTION_DTYPE array, an (n, 4) numeric array of (code, module,
    connector, angle_deg) rows, a MotionSequence, or None (no action)."""
    if actions is None:
        return robot_pb2.MotionSequence()
    if isinstance(actions, robot_pb2.MotionSequence):
        return actions
    array = np.asarray(actions)
    names = array.dtype.names
    if names is not None:
        missing = [f for f in _MOTION_FIELDS if f not in names]
        if missing or array.ndim != 1:
            raise errors.InvalidArgument(f"motions.actions: expected a 1-D array with fields {_MOTION_FIELDS}, "
                                         f"got {array.dtype} of shape {array.shape}")
        rows = zip(*(array[f].tolist() for f in _MOTION_FIELDS))
    else:
        if array.size == 0:
            return robot_pb2.MotionSequence()
        if array.ndim != 2 or array.shape[1] != 4:
            raise errors.InvalidArgument("motions.actions: expected (n, 4) rows of (code, module, connector, "
                                         f"angle_deg), got shape {array.shape}")
        rows = array.tolist()
    sequence = robot_pb2.MotionSequence()
    for i, (code, module, connector, angle) in enumerate(rows):
        for name, value in (("code", code), ("module", module), ("connector", connector)):
            if not float(value).is_integer() or value < 0:
                raise errors.InvalidArgument(f"motions.actions[{i}].{name}: {value} is not a whole number >= 0")
        sequence.actions.add(code=int(code), module=int(module), connector=int(connector), angle_deg=float(angle))
    return sequence


def pair(motions: Union[robot_pb2.MotionSequence, npt.ArrayLike, None] = None,
         weights: Optional[npt.ArrayLike] = None, hidden_size: int = 0,
         controller: Optional[robot_pb2.ControllerGenome] = None) -> sim_pb2.EvaluationPair:
    """An EvaluationPair from a motion sequence (see motions()) and controller weights (an
    array-like, see controller()) or a ControllerGenome."""
    if controller is not None and weights is not None:
        raise TypeError("pair: weights or controller, not both")
    genome = controller if controller is not None else _controller(weights if weights is not None else [],
                                                                   hidden_size)
    return sim_pb2.EvaluationPair(motions=_motions(motions), controller=genome)


_controller, _motions = controller, motions  # pair()'s parameters shadow them


def distances(evaluations: Iterable[sim_pb2.Evaluation]) -> npt.NDArray[np.float64]:
    """The distance_cm of each Evaluation, a float64 array (0 where the evaluation failed)."""
    return np.array([e.distance_cm for e in evaluations], dtype=np.float64)


def plain(value: Any) -> Any:
    """`value` with every NumPy array and scalar in it (in dicts, lists and tuples) turned into
    Python lists and numbers, as json_format.ParseDict takes them."""
    if isinstance(value, np.ndarray):
        names = value.dtype.names
        if names is not None:
            return [{f: row[f].item() for f in names} for row in value]
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value
