"""Genomes as NumPy arrays (coevo_client.genomes), both ways, without a server."""
import numpy as np
import pytest

import coevo_client
from coevo_client import pb

WEIGHTS = [0.5, -1.25, 2.0, 0.0]
ACTIONS = [pb.Action(code=pb.Action.ROTATE, module=1, connector=0, angle_deg=90.0),
           pb.Action(code=pb.Action.CONNECT, module=3, connector=4, angle_deg=0.0)]


def _task():
    return pb.PairTask(id=7, pair=pb.EvaluationPair(motions=pb.MotionSequence(actions=ACTIONS),
                                                    controller=pb.ControllerGenome(hidden_size=5, weights=WEIGHTS)))


def test_arrays_out():
    task = _task()
    for carrier in (task, task.pair, pb.RunBest(pair=task.pair), task.pair.controller):
        w = coevo_client.weights(carrier)
        assert w.dtype == np.float64 and w.shape == (4,) and w.tolist() == WEIGHTS
    w[0] = 99  # a copy
    assert task.pair.controller.weights[0] == 0.5
    m = coevo_client.motion_array(task)
    assert m.dtype == coevo_client.MOTION_DTYPE and m.shape == (2,)
    assert m["code"].tolist() == [pb.Action.ROTATE, pb.Action.CONNECT]
    assert m["module"].tolist() == [1, 3] and m["connector"].tolist() == [0, 4]
    assert m["angle_deg"].tolist() == [90.0, 0.0]
    assert coevo_client.motion_array(pb.MotionSequence()).shape == (0,)
    with pytest.raises(TypeError):
        coevo_client.weights(pb.Evaluation())


def test_arrays_in():
    task = _task()
    m = coevo_client.motion_array(task)
    assert coevo_client.pair(motions=m, weights=coevo_client.weights(task), hidden_size=5) == task.pair
    rows = np.array([[1, 1, 0, 90.0], [2, 3, 4, 0.0]])  # (n, 4) numeric, in MOTION_DTYPE's column order
    assert coevo_client.motions(rows) == task.pair.motions
    assert coevo_client.motions(None) == pb.MotionSequence() and coevo_client.motions(np.empty((0, 4))) == pb.MotionSequence()
    g = coevo_client.controller(np.arange(3, dtype=np.float32), hidden_size=2)
    assert list(g.weights) == [0.0, 1.0, 2.0] and g.hidden_size == 2
    p = coevo_client.pair(controller=g)
    assert p.controller == g and not p.motions.actions
    with pytest.raises(coevo_client.InvalidArgument) as e:
        coevo_client.controller(np.zeros((2, 2)))
    assert e.value.field == "controller.weights"
    with pytest.raises(coevo_client.InvalidArgument) as e:
        coevo_client.motions(np.zeros((2, 3)))
    assert e.value.field == "motions.actions"
    with pytest.raises(coevo_client.InvalidArgument) as e:
        coevo_client.motions([[1, 1.5, 0, 0]])
    assert e.value.field == "motions.actions[0].module"
    with pytest.raises(TypeError):
        coevo_client.pair(weights=[1.0], controller=g)


def test_numpy_inside_dicts_and_results():
    task = _task()
    as_dict = {"motions": {"actions": coevo_client.motion_array(task)},
               "controller": {"hidden_size": np.uint32(5), "weights": np.array(WEIGHTS)}}
    assert coevo_client.to_message(as_dict, pb.EvaluationPair) == task.pair
    spec = coevo_client.to_message({"generations": np.int64(3), "physics": {"control_steps": np.int32(20)}},
                                   pb.ExperimentSpec)
    assert spec.generations == 3 and spec.physics.control_steps == 20
    tasks = coevo_client.Tasks([task, _task()], pb.RUNNING)
    assert tasks.weights().shape == (2, 4) and tasks.ids == [7, 7]
    assert [m.shape for m in tasks.motions()] == [(2,), (2,)]
    assert coevo_client.Tasks([], pb.RUNNING).weights().shape == (0, 0)
    distances = coevo_client.distances([pb.Evaluation(distance_cm=1.5), pb.Evaluation(failed=True)])
    assert distances.dtype == np.float64 and distances.tolist() == [1.5, 0.0]
