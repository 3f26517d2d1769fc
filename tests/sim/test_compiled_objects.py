"""The compiled step covers scenes with objects and striped walls: bit for bit the numpy step."""

import numpy as np
import pytest

from rig.interface import Optics, RobotParams
from rig.scene import load_scene
from sim import SimRig
from evolution.arena import random_free_pose

ROBOT = RobotParams()


def _run(scene, backend, n=16, steps=150):
    rng = np.random.default_rng(7)
    p0 = np.stack([random_free_pose(np.random.default_rng(s), scene, ROBOT.radius) for s in range(n)])
    rig = SimRig(n, backend=backend)
    obs = rig.reset(scene, Optics.paired(0.6, 0.4), p0, seed=list(range(n)))
    out = []
    for k in range(steps):
        motors = np.ones((n, 2)) if k % 40 < 10 else rng.uniform(-1, 1, (n, 2))   # drive into things too
        obs = rig.step(motors)
        out.append(np.concatenate([rig.poses().ravel(), obs.eyes.ravel(), obs.touch.ravel(), rig.collision]))
    return rig, np.array(out)


@pytest.mark.parametrize("name", ["obstacles", "maze", "moving-object", "striped-corridor", "dark-mark", "doorway"])
def test_the_compiled_step_in_a_scene_with_objects_is_the_numpy_step_bit_for_bit(name):
    scene = load_scene(name)
    fast, a = _run(scene, "numba")
    _, b = _run(scene, "numpy")
    assert fast._compiled is not None
    assert (a[:, -16:] != 0).any(), "no robot struck anything: the test would not see the contact path"
    assert np.array_equal(a, b)
