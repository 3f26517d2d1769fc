"""What the simulated gantry offers the calibration tool: mis-set steps/mm, real far switches,
uneven light, scenes with objects in the mirror, and a touch board on mocktouch://."""

from __future__ import annotations


import numpy as np
import pytest
import serial

from rig.scene import Arena, Scene, SceneObject
from sim.gantry.camera import cast_from_mirror
from sim.gantry.device import GrblDevice, MachineConfig, SimClock
from sim.gantry.lighting import Lighting
from sim.gantry.touchboard import TouchBoardConfig, mock_touch_board
from sim.vision import cast_rays


def _device(**kw) -> GrblDevice:
    kw.setdefault("start_position", (0.0, 0.0, 0.0))
    d = GrblDevice(MachineConfig(homing=False, **kw), SimClock())
    d.transmit()
    return d


def _say(d: GrblDevice, text: str) -> list[str]:
    return d.exchange(text)


def test_with_true_steps_per_mm_the_carriage_moves_dollar100_over_true_per_commanded_mm():
    d = _device(true_steps_per_mm=(81.0, 79.0, 400.0))
    _say(d, "G90 G1 X100 Y100 F6000\n")
    d.advance(5.0)
    assert d.machine_position()[:2].tolist() == [100.0, 100.0]
    assert d.physical_position()[:2] == pytest.approx([100 * 80 / 81, 100 * 80 / 79])
    _say(d, "$100=81\n")                                  # GRBL keeps the step count: MPos changes, the carriage does not
    assert d.physical_position()[0] == pytest.approx(100 * 80 / 81)
    assert d.machine_position()[0] == pytest.approx(100 * 80 / 81)


def test_far_limit_switches_trip_where_they_physically_are_even_with_soft_limits_on():
    d = GrblDevice(MachineConfig(limit_switches=(300.0, 600.0, 200.0), start_position=(400.0, 300.0, 50.0)), SimClock())
    _say(d, "$H\n")
    d.advance(30.0)
    d.transmit()
    assert _say(d, "G90 G1 X-400 F6000\n") == ["ok"]     # inside $130 (machine space [-600, 0]), so GRBL takes it
    d.advance(10.0)
    assert d.alarm == 1 and 299.5 < d.physical_position()[0] <= 300.0   # the switch 300 mm from the home switch at 600


def test_lighting_scales_levels_by_its_gain_field():
    field = Lighting(gain=0.5, gradient=(0.4, 0.0), vignetting=0.2).field(11, 21)
    assert field[5, 10] == pytest.approx(0.5)
    assert field[5, 20] > field[5, 10] > field[5, 0]
    img = Lighting(gain=0.5, offset=3.0).apply(np.full((4, 4), 100.0, np.float32))
    assert np.allclose(img, 53.0)
    with pytest.raises(ValueError):
        Lighting(gain=0.0)


def test_rays_from_the_cone_see_objects_at_their_own_start_heights():
    scene = Scene(arena=Arena("circle", 1.0), objects=(SceneObject("cylinder", x=0.5, radius=0.05, height=0.1, brightness=0.5),))
    z = np.array([0.02, 0.05, 0.08, 0.12])
    el = np.zeros(4)
    got = cast_from_mirror(scene, np.zeros(4), np.zeros(4), z, np.zeros(4), el)
    want = [cast_rays(scene, 0.0, 0.0, float(h), 0.0, 0.0) for h in z]
    assert np.allclose(got, np.ravel(want)) and got.tolist() == [0.5, 0.5, 0.5, 0.0]    # the grey post, then over it the black wall


def test_the_touch_board_answers_its_line_protocol_and_the_finger_follows_the_wiring():
    cfg = TouchBoardConfig(lead=0.1, hold=0.2, gap=0.2)
    board = mock_touch_board("support-touch", cfg)
    port = serial.serial_for_url("mocktouch://support-touch", timeout=0)
    port.write(b"I\n")
    assert port.read(port.in_waiting).decode() == "ID toytown-touch-sim 1.0\n"
    port.write(b"?\n")
    rest = [int(v) for v in port.read(port.in_waiting).decode().split()[1:]]
    assert rest == pytest.approx(cfg.rest, abs=20)
    port.clock.sleep(0.15)
    assert board.pressed_now() == {cfg.wiring[0]}
    port.clock.sleep(0.4)
    assert board.pressed_now() == {cfg.wiring[1]}
    port.write(b"X\n")
    assert port.read(port.in_waiting) == b"E unknown command\n"
    with pytest.raises(ValueError):
        TouchBoardConfig(wiring=(0, 0, 1, 2, 3, 4, 5, 6))
