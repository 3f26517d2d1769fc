"""Touch: virtual touch means what the sim's touch means; the touch board's line protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.gantry.calibration import TouchCalibration, TouchChannel
from rig.gantry.grbl import MonotonicClock
from rig.gantry.touch import TouchBoard, virtual_touch
from rig.interface import RigError, RobotParams
from rig.scene import Arena
from sim.physics import SimParams
from sim.touch import touch_sensors


@pytest.mark.parametrize("arena", [Arena("circle", 1.0), Arena("rectangle", width=1.6, depth=1.0)])
def test_virtual_touch_reads_as_the_sims_touch(arena):
    rng = np.random.default_rng(5)
    params = SimParams()
    half = np.array([1.0, 1.0]) * arena.radius if arena.shape == "circle" else np.array([arena.width, arena.depth]) / 2
    n = 0
    for _ in range(400):
        xy = rng.uniform(-1, 1, 2) * (half - params.robot.radius)
        if arena.shape == "circle" and np.hypot(*xy) > arena.radius - params.robot.radius:
            continue
        pose = np.array([*xy, rng.uniform(-math.pi, math.pi)])
        want = touch_sensors(arena, pose[None], params)[0]
        assert np.array_equal(virtual_touch(arena, pose, params.robot), want)
        n += want.any()
    assert n > 20           # plenty of poses touched something


class FakeBoard:
    """The wire of a touch board: answers '?' with a T line and 'I' with its id."""

    def __init__(self, readings, reply=None):
        self.readings, self.reply, self.out = readings, reply, bytearray()

    def write(self, data):
        for cmd in data.decode().split("\n"):
            if cmd == "?":
                self.out += (self.reply or ("T " + " ".join(str(v) for v in self.readings))).encode() + b"\n"
            elif cmd == "I":
                self.out += b"ID toytown-touch 1.0\n"
            elif cmd:
                self.out += b"E unknown command\n"

    @property
    def in_waiting(self):
        return len(self.out)

    def read(self, n):
        data, self.out[:] = bytes(self.out[:n]), self.out[n:]
        return data

    def close(self):
        pass


RING = TouchCalibration((
    TouchChannel(0, 0.0), TouchChannel(1, math.pi / 2), TouchChannel(2, math.pi), TouchChannel(3, -math.pi / 2),
    TouchChannel(4, math.radians(40), "whisker"), TouchChannel(5, math.radians(-40), "whisker", invert=True),
))


def test_board_bumpers_turn_with_the_virtual_heading():
    wire = FakeBoard([900, 0, 0, 0, 0, 1023])          # channel 0 (machine +x) pressed; whisker 5 inverted, not pressed
    board = TouchBoard(wire, RING, MonotonicClock())
    assert board.identify() == "toytown-touch 1.0"
    p = RobotParams()
    ahead = board.read(0.0, p)
    behind = board.read(math.pi, p)
    assert list(ahead[:2]) == [1.0, 0.0] and list(behind[:2]) == [0.0, 1.0]
    assert ahead[2] == 0.0 and ahead[3] == 0.0


def test_board_whiskers_take_the_channel_nearest_their_bearing():
    wire = FakeBoard([0, 0, 0, 0, 800, 1023])
    p = RobotParams()
    out = TouchBoard(wire, RING, MonotonicClock()).read(0.0, p)
    assert out[2] == 1.0 and out[3] == 0.0 and out[4] == 0.0


def test_a_board_without_whisker_channels_leaves_them_to_virtual_touch():
    cal = TouchCalibration((TouchChannel(0, 0.0), TouchChannel(1, math.pi)))
    out = TouchBoard(FakeBoard([0, 700]), cal, MonotonicClock()).read(0.0, RobotParams())
    assert list(out[:2]) == [0.0, 1.0] and np.all(np.isnan(out[2:]))


@pytest.mark.parametrize("reply,match", [("T 1 2 x", "garbled"), ("Q", "unexpected reply"), ("E sensor fault", "sensor fault")])
def test_a_bad_board_reply_is_one_clear_error(reply, match):
    with pytest.raises(RigError, match=match):
        TouchBoard(FakeBoard([0] * 6, reply), RING, MonotonicClock()).read(0.0, RobotParams())


def test_a_silent_board_times_out():
    class Silent(FakeBoard):
        def write(self, data):
            pass

    with pytest.raises(RigError, match=r"no reply to '\?' within 0.05 s"):
        TouchBoard(Silent([]), RING, MonotonicClock(), timeout=0.05).read(0.0, RobotParams())
