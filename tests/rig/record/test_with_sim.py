"""RecordingRig around the real SimRig: what the file replays is what the sim did."""

import math

import numpy as np

from rig.interface import Optics
from rig.record.episode import RecordingRig
from rig.record.mcap_io import GenerationWriter, read_episodes
from rig.scene import cylinder
from sim import SimRig

from .conftest import make_meta


def test_poses_replayed_from_the_file_are_the_poses_the_sim_produced(tmp_path):
    n, steps = 4, 30
    rng = np.random.default_rng(0)
    start = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    motors = rng.uniform(-1, 1, (steps, n, 2))
    optics = [Optics.paired(1.2, 0.4), Optics.blind(), Optics.paired(0.6, 1.0), Optics.paired(1.2, 0.4)]

    bare = SimRig(n)
    bare.reset(cylinder(), optics, start, seed=5)
    truth = [bare.poses()]
    for m in motors:
        bare.step(m)
        truth.append(bare.poses())
    truth = np.stack(truth, axis=1)

    with RecordingRig(SimRig(n)) as rig:
        rig.begin([make_meta(0, i, 0, blind=(i == 1)) for i in range(n)])
        rig.reset(cylinder(), optics, start, seed=5)
        for m in motors:
            rig.step(m)
        episodes = rig.episodes()
    with GenerationWriter(tmp_path / "gen-0000.mcap", 0) as w:
        for ep in episodes:
            w.write(ep)
    back = list(read_episodes(tmp_path / "gen-0000.mcap"))
    assert len(back) == n
    for i, ep in enumerate(back):
        assert ep.poses.tobytes() == np.ascontiguousarray(truth[i]).tobytes()
        assert ep.motors.tobytes() == np.ascontiguousarray(motors[:, i]).tobytes()
    assert back[1].eyes.shape == (steps + 1, 0) and back[0].eyes.shape == (steps + 1, 2)
