"""check_rig: a correct toy backend passes; each broken contract is caught and named."""

from __future__ import annotations

import numpy as np
import pytest

from rig.check import RigCheckError, check_rig
from rig.interface import Observation, RigBase, RigError, ToytownError, as_motor_array, stack_optics


class ToyRig(RigBase):
    """A minimal correct backend: robots glide by their motor signals, eyes are seeded noise."""

    def __init__(self, robots: int = 3) -> None:
        self.robots = robots
        self._closed = False
        self._p = np.zeros((robots, 3))

    def reset(self, scene, optics, poses, *, seed=None):
        if self._closed:
            raise RigError("closed")
        _, _, self._mask = stack_optics(optics, self.robots)
        self._rng = np.random.default_rng(seed)
        self._p = np.array(poses, dtype=float)
        self._t = 0
        return self._obs()

    def step(self, motors):
        if self._closed:
            raise RigError("closed")
        m = as_motor_array(motors, self.robots)
        self._p[:, :2] = np.clip(self._p[:, :2] + 0.01 * m, -0.5, 0.5)
        self._t += 1
        return self._obs()

    def _obs(self):
        eyes = self._rng.uniform(0, 1, self._mask.shape) * self._mask
        return Observation(eyes, np.zeros((self.robots, 6)), 0.1 * self._t)

    def poses(self):
        return self._p.copy()

    def close(self):
        self._closed = True


def test_a_correct_backend_passes_every_check():
    done = check_rig(ToyRig(3), steps=5)
    for name in ("reset observation", "time increasing", "determinism", "blind optics", "mixed optics",
                 "close idempotent", "step after close"):
        assert name in done


def test_a_single_robot_backend_skips_only_the_mixed_optics_check():
    done = check_rig(ToyRig(1), steps=5)
    assert "mixed optics" not in done and "determinism" in done


class EyesTooBright(ToyRig):
    def _obs(self):
        o = super()._obs()
        return Observation(o.eyes * 2.0 + 0.1, o.touch, o.time)


class WrongTouchShape(ToyRig):
    def _obs(self):
        o = super()._obs()
        return Observation(o.eyes, np.zeros((self.robots, 4)), o.time)


class UnseededNoise(ToyRig):
    def reset(self, scene, optics, poses, *, seed=None):
        return super().reset(scene, optics, poses, seed=None)


class FrozenClock(ToyRig):
    def _obs(self):
        o = super()._obs()
        return Observation(o.eyes, o.touch, 0.0)


class SharedPoses(ToyRig):
    def poses(self):
        return self._p


class CloseOnce(ToyRig):
    def close(self):
        if self._closed:
            raise RuntimeError("already closed")
        self._closed = True


class IgnoresMask(ToyRig):
    def _obs(self):
        o = super()._obs()
        return Observation(np.full(self._mask.shape, 0.5), o.touch, o.time)


class LivesAfterClose(ToyRig):
    def close(self):
        pass


class AcceptsAnyMotors(ToyRig):
    def step(self, motors):
        self._t += 1
        return self._obs()


@pytest.mark.parametrize(
    "rig,check",
    [
        (EyesTooBright(), "outside [0, 1]"),
        (WrongTouchShape(), "touch has shape"),
        (UnseededNoise(), "determinism"),
        (FrozenClock(), "time did not increase"),
        (SharedPoses(), "poses copy"),
        (CloseOnce(), "close idempotent"),
        (IgnoresMask(), "mixed optics"),
        (LivesAfterClose(), "step after close"),
        (AcceptsAnyMotors(), "bad motor shape"),
    ],
    ids=lambda v: v if isinstance(v, str) else type(v).__name__,
)
def test_a_broken_contract_is_reported_by_name(rig, check):
    with pytest.raises(RigCheckError) as e:
        check_rig(rig, steps=5)
    assert check in str(e.value)


def test_rig_check_error_is_both_a_user_error_and_an_assertion():
    assert issubclass(RigCheckError, ToytownError) and issubclass(RigCheckError, AssertionError)
