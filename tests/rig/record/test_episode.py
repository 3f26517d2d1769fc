import math

import numpy as np
import pytest

from rig.interface import Optics, RigError
from rig.record.episode import Episode, RecordError, RecordingRig
from rig.scene import cylinder

from .conftest import FakeRig, make_meta


def _run(rig: RecordingRig, steps: int, rng, *, note=True):
    """Drive the wrapper; return what the loop itself saw (poses after each step, motors, outputs)."""
    seen_poses, seen_motors, seen_out = [rig.poses()], [], []
    for t in range(steps):
        m = rng.uniform(-1, 1, (rig.robots, 2))
        out = rng.uniform(0, 1, (rig.robots, 4))
        if note and t % 2 == 0:
            rig.note_activity(out)
            seen_out.append(out)
        else:
            seen_out.append(np.full((rig.robots, 4), np.nan))
        rig.step(m)
        seen_motors.append(m)
        seen_poses.append(rig.rig.poses())
    return np.stack(seen_poses, 1), np.stack(seen_motors, 1), np.stack(seen_out, 1)


def test_recording_rig_buffers_every_step_of_every_robot_exactly():
    rig = RecordingRig(FakeRig(3))
    metas = [make_meta(1, i, 0) for i in range(3)]
    rig.begin(metas)
    rig.reset(cylinder(), Optics.paired(1.0, 0.3), np.zeros((3, 3)), seed=1)
    poses, motors, outputs = _run(rig, 25, np.random.default_rng(0))
    eps = rig.episodes()
    assert len(eps) == 3
    for i, ep in enumerate(eps):
        assert isinstance(ep, Episode) and ep.meta is metas[i]
        assert ep.steps == 25 and ep.time.shape == (26,) and ep.eyes.shape == (26, 2)
        assert np.array_equal(ep.poses, poses[i])
        assert np.array_equal(ep.motors, motors[i])
        assert np.array_equal(ep.outputs, outputs[i], equal_nan=True)
        assert np.isnan(ep.outputs[1]).all() and not np.isnan(ep.outputs[0]).any()
        assert ep.time[-1] == pytest.approx(2.5)
        ep.check()


def test_recording_rig_keeps_each_robots_own_receptors_in_a_mixed_batch():
    rig = RecordingRig(FakeRig(2))
    rig.begin([make_meta(0, 0, 0, blind=True), make_meta(0, 1, 0)])
    rig.reset(cylinder(), [Optics.blind(), Optics.paired(1.0, 0.3)], np.zeros((2, 3)))
    rig.step(np.ones((2, 2)))
    blind, sighted = rig.episodes()
    assert blind.eyes.shape == (2, 0) and sighted.eyes.shape == (2, 2)


def test_episodes_are_copies_and_reset_starts_a_new_batch():
    rig = RecordingRig(FakeRig(2))
    rig.reset(cylinder(), Optics.paired(1.0, 0.3), np.zeros((2, 3)))
    rig.step(np.ones((2, 2)))
    first = rig.episodes()
    first[0].poses[:] = 99.0
    assert not np.any(rig.episodes()[0].poses == 99.0)
    assert first[0].meta.episode_id == "r000" and first[0].meta.scene["name"] == "cylinder"
    rig.reset(cylinder(), Optics.paired(1.0, 0.3), np.ones((2, 3)) * 0.1)
    again = rig.episodes()
    assert again[0].steps == 0 and again[0].poses.shape == (1, 3)


def test_begin_needs_one_meta_per_robot_and_step_needs_reset():
    rig = RecordingRig(FakeRig(2))
    with pytest.raises(ValueError, match="2 robots"):
        rig.begin([make_meta(0, 0, 0)])
    with pytest.raises(RigError, match="before reset"):
        rig.step(np.zeros((2, 2)))


def test_close_closes_the_wrapped_rig_once():
    inner = FakeRig(1)
    with RecordingRig(inner) as rig:
        rig.close()
    assert inner.closed == 1


def test_episode_check_names_a_wrong_shape():
    rig = RecordingRig(FakeRig(1))
    rig.reset(cylinder(), Optics.paired(1.0, 0.3), np.zeros((1, 3)))
    rig.step(np.zeros((1, 2)))
    ep = rig.episodes()[0]
    ep.touch = ep.touch[:, :5]
    with pytest.raises(RecordError, match="touch has shape"):
        ep.check()


def test_eccentricity_is_the_largest_receptor_direction():
    assert make_meta(0, 0, 0).eccentricity == pytest.approx(0.4)
    assert make_meta(0, 0, 0, blind=True).eccentricity == 0.0
    assert math.isnan(make_meta(0, 0, 0).fitness)


def test_importing_rig_record_does_not_load_rerun_matplotlib_or_foxglove():
    import subprocess
    import sys

    code = ("import sys, rig.record; "
            "print(sorted(m for m in ('rerun', 'matplotlib', 'foxglove') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
