import math

import numpy as np

from rig.interface import Optics, stream_normals, robot_keys
from rig.scene import cylinder
from sim import SimRig


def run(rig, optics, poses, seeds, motors):
    obs = [rig.reset(cylinder(), optics, poses, seed=seeds)]
    for m in motors:
        obs.append(rig.step(m))
    return np.stack([o.eyes for o in obs]), np.stack([o.touch for o in obs]), rig.poses()


def test_an_episode_gives_the_same_noisy_run_alone_or_inside_a_batch():
    rng = np.random.default_rng(0)
    poses = np.array([[0.0, 0.0, 0.3], [0.5, 0.1, 2.0], [-0.3, 0.4, -1.0]])
    optics = [Optics.paired(math.pi / 2, 0.6), Optics.paired(1.0, 0.2), Optics.paired(2.0, 1.2)]
    seeds = [11, 22, 33]
    motors = rng.uniform(-1, 1, size=(60, 3, 2))
    eyes, touch, final = run(SimRig(3), optics, poses, seeds, motors)
    eyes1, touch1, final1 = run(SimRig(1), [optics[1]], poses[1:2], seeds[1:2], motors[:, 1:2])
    assert np.array_equal(eyes[:, 1], eyes1[:, 0])
    assert np.array_equal(touch[:, 1], touch1[:, 0])
    assert np.array_equal(final[1], final1[0])


def test_noise_streams_are_prefix_stable_and_roughly_standard_normal():
    keys = robot_keys(5, 400)
    a = stream_normals(keys, 3, 7)
    b = stream_normals(keys, 3, 2)
    assert np.array_equal(a[:, :2], b)
    z = stream_normals(keys, 4, 500)
    assert abs(z.mean()) < 0.01 and abs(z.std() - 1) < 0.01
    assert not np.array_equal(stream_normals(keys, 4, 3), stream_normals(keys, 5, 3))
