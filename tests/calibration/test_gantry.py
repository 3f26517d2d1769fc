"""The machine against the simulated gantry: settings, steps per mm (also when $100 is wrong),
the travel from the far limit switches, and soft limits inside it."""

from __future__ import annotations

import numpy as np
import pytest

import sim.gantry as sg
from calibration.gantry import (
    check_settings, check_steps, home, probe_travel, soft_limits, travel_from, verify_reach,
)
from rig.gantry import GrblClient, open_serial
from rig.gantry.calibration import CalibrationError, calibration_from_table
from rig.gantry.camera import open_camera

from .conftest import mark, target

CORNER = np.array([150.0, 200.0])


def _connect(bench):
    port = f"mockgrbl://{bench.name}"
    client = GrblClient(open_serial(port, "gantry port"), port=port)
    client.read_frame(client.read_settings())
    home(client, homing=True)
    return client


def test_settings_toytown_cannot_use_are_problems_and_risky_ones_warnings():
    good = {100: 80, 101: 80, 110: 6000, 111: 6000, 120: 800, 121: 800, 130: 600, 131: 600, 20: 1, 21: 1, 22: 1, 13: 0}
    assert check_settings(good).ok and not check_settings(good).warnings
    bad = {**good, 13: 1, 101: 0}
    del bad[130]
    r = check_settings({**bad, 20: 0, 21: 0, 22: 0})
    assert not r.ok and any("$130" in p for p in r.problems) and any("$101=0" in p for p in r.problems)
    assert any("inches" in p for p in r.problems)
    assert [w.split()[0] for w in r.warnings] == ["homing", "GRBL's", "hard"]


@pytest.mark.parametrize("true", [(80.0, 80.0), (80.8, 79.6)])
def test_steps_per_mm_are_measured_within_half_a_percent(make_bench, true):
    machine = sg.MachineConfig(true_steps_per_mm=(*true, 400.0))
    b = make_bench(sg.BenchConfig(machine=machine))
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    client = _connect(b)
    cam = open_camera(f"sim://{b.name}", clock=client.clock)
    cam.stage(target(objects=[mark(CORNER), mark(CORNER + (200, 0)), mark(CORNER + (0, 200))]))
    grab = lambda: cam.capture(not_before=client.clock.now()).image      # noqa: E731
    for axis, far in ((0, CORNER + (200, 0)), (1, CORNER + (0, 200))):
        r = check_steps(client, grab, mirror, CORNER, far, steps_per_mm=80.0)
        assert r.axis == axis and r.commanded == 200.0 and r.response > 0.5
        assert r.corrected == pytest.approx(true[axis], rel=0.005)
        assert r.error == pytest.approx(80.0 / true[axis] - 1.0, abs=0.002)    # the known error, measured
        assert abs(r.across) < 0.5
    client.close()


def test_a_target_off_the_axes_is_refused(make_bench):
    b = make_bench()
    client = _connect(b)
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    with pytest.raises(CalibrationError, match="along X or Y"):
        check_steps(client, lambda: None, mirror, CORNER, CORNER + (100, 100), steps_per_mm=80.0)


def test_the_probe_finds_the_far_switches_and_the_soft_limits_sit_inside_the_travel(make_bench):
    machine = sg.MachineConfig(limit_switches=(560.0, 590.0, 200.0))       # $130/$131 claim 600: set too long
    b = make_bench(sg.BenchConfig(machine=machine))
    client = _connect(b)
    settings = client.read_settings()
    switches = tuple(probe_travel(client, settings, axis) for axis in (0, 1))
    assert switches == pytest.approx((560.0, 590.0), abs=0.1)
    assert client.read_settings()[20] == 1 and b.device.state == "Idle"      # soft limits back on, homed again
    tr = travel_from(settings, switches)
    assert tr.differs and tr.configured == (600.0, 600.0)
    lo, hi = soft_limits(tr.travel, 5.0, tr.start(client.frame))
    assert hi == (595.0, 595.0)                                          # the home end: table 600 is MPos 0
    assert all(lo[i] >= 600.0 - machine.limit_switches[i] + 5.0 for i in (0, 1))   # the far switches 560, 590 mm from it
    reached = verify_reach(client, lo, hi, 6000.0)
    assert len(reached) == 4 and b.device.alarm is None
    phys = b.device.physical_position()
    assert 40.0 <= phys[0] <= 600.0 and 10.0 <= phys[1] <= 600.0
    client.close()


def test_without_switches_past_the_travel_the_configured_travel_stands(make_bench):
    b = make_bench()                             # the mock's switches sit 1 mm past $130
    client = _connect(b)
    settings = client.read_settings()
    sw = probe_travel(client, settings, 0)
    tr = travel_from(settings, (sw, None))
    assert tr.travel == (600.0, 600.0) and not tr.differs
    client.close()


def test_probing_needs_hard_limits_and_margins_must_leave_room(make_bench):
    with pytest.raises(CalibrationError, match=r"hard limits \(\$21=1\)"):
        probe_travel(None, {21: 0, 22: 1, 130: 600.0}, 0)
    with pytest.raises(CalibrationError, match="leaves no room"):
        soft_limits((600.0, 8.0), 5.0)


def test_a_probe_cut_short_by_a_stall_reports_it_and_turns_grbls_soft_limits_back_on(make_bench):
    from rig.interface import RigError
    from sim.gantry.device import Fault

    machine = sg.MachineConfig(limit_switches=(560.0, 590.0, 200.0))
    b = make_bench(sg.BenchConfig(machine=machine))
    client = _connect(b)
    settings = client.read_settings()
    b.device.inject(Fault("stall", at_line=len(b.device.lines) + 3))   # during the slow crawl to the switch
    with pytest.raises(RigError, match="stalled"):                     # the stall is named, not the reset's ALARM:3
        probe_travel(client, settings, 0)
    assert b.device.settings[20] == 1                                   # GRBL's own soft limits are back on
    assert b.device.state != "Run"
