"""GantryRig over the simulated gantry: the Rig contract, safety under a fuzzed controller,
faults, alarms, the watchdog, and the rig's own options."""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest

import sim.gantry as sg
from rig.check import check_rig
from rig.gantry import GrblAlarm
from rig.gantry.calibration import calibration_from_table
from rig.interface import Optics, RigError
from rig.scene import cylinder
from sim.gantry.device import Fault, GrblDevice, MachineConfig, RealClock
from sim.gantry.pty import serve_pty

from .conftest import small_bench_config

PAIRED = Optics.paired(math.pi / 4, math.pi / 5)


def test_check_rig_passes_over_mockgrbl(make_bench, open_rig):
    b = make_bench(sg.BenchConfig())
    assert "determinism" in check_rig(open_rig(b))


def test_check_rig_passes_in_continuous_mode(make_bench, open_rig):
    b = make_bench()
    assert "determinism" in check_rig(open_rig(b, mode="continuous"), steps=10)
    assert any(s.startswith("$J=") for _, s in b.device.lines)


def test_check_rig_passes_over_a_pty_in_real_time(make_bench, open_rig):
    fast = MachineConfig(max_rate=(60000.0, 60000.0, 1000.0), accel=(20000.0, 20000.0, 100.0), homing_seek=60000.0)
    b = make_bench(small_bench_config(machine=fast), time="real")
    b.device = GrblDevice(fast, RealClock(scale=10.0), name=b.name)    # the machine runs 10x real time
    server = serve_pty(b.device)
    try:
        rig = open_rig(b, port=server.path)
        assert "determinism" in check_rig(rig, steps=4)
    finally:
        server.close()
    assert any(s.startswith("G90 G53 G1") for _, s in b.device.lines)


def _moves_received(device: GrblDevice) -> np.ndarray:
    """X, Y (machine coordinates) of every motion line in the raw bytes the device received."""
    text = bytes(device.received).decode("ascii", errors="replace")
    out = []
    for line in re.split(r"[\r\n]", text):
        line = re.sub(r"[?!~\x18\x85]", "", line).upper()
        if re.search(r"\bG0?[01]\b|G90G1|G53G1|\$J=", line.replace(" ", "")) or "$J=" in line:
            x = re.search(r"X(-?[\d.]+)", line)
            y = re.search(r"Y(-?[\d.]+)", line)
            assert x and y, f"a motion line without both axes: {line!r}"
            out.append((float(x.group(1)), float(y.group(1))))
    return np.array(out)


@pytest.mark.parametrize("mode", ["stepped", "continuous"])
def test_fuzzed_controller_never_sends_a_target_outside_the_soft_limits(make_bench, open_rig, mode):
    b = make_bench()
    table = sg.bench_calibration_table(b.name)
    table["gantry"]["soft_max"] = [400.0, 430.0]      # cuts the arena (machine x 120..480, y 120..480)
    table["gantry"]["soft_min"] = [150.0, 5.0]
    cal = calibration_from_table(table)
    rig = open_rig(b, cal, mode=mode, motor_noise=0.3)
    rng = np.random.default_rng(7)
    steps = 2400 if mode == "stepped" else 600
    adversarial = [np.array([[1.0, 1.0]]), np.array([[np.nan, np.inf]]), np.array([[1e9, -1e9]]),
                   np.array([[-np.inf, 1.0]]), np.array([[0.9, 0.3]])]
    for episode in range(6):
        r, a = 0.45 * rng.uniform(), rng.uniform(-math.pi, math.pi)
        heading = rng.uniform(-0.5, 0.5) if episode % 2 == 0 else rng.uniform(-3, 3)
        rig.reset(cylinder(), Optics.blind(), np.array([[r * math.cos(a) - 0.1, r * math.sin(a), heading]]), seed=episode)
        for i in range(steps // 6):
            if i < 50:
                m = np.array([[1.0, 1.0]])          # straight at the cut side
            elif i % 3 == 0:
                m = adversarial[rng.integers(len(adversarial))] * rng.choice([-1, 1])
            else:
                m = rng.uniform(-3, 3, (1, 2))
            rig.step(m)
    rig.close()
    xy = _moves_received(b.device)
    assert len(xy) > steps // 2
    low = np.array(cal.gantry.machine_low)                # the soft limits in machine coordinates
    lo, hi = np.array(cal.gantry.soft_min) + low, np.array(cal.gantry.soft_max) + low
    assert np.all(xy >= lo - 1e-3) and np.all(xy <= hi + 1e-3)
    assert np.isclose(xy[:, 0].max(), 400.0 + low[0], atol=0.5), "the fuzz never reached the cut side of the arena"
    assert b.device.alarm is None and b.device.overflows == 0


def _episode_until_error(rig, steps=60):
    obs = []
    rng = np.random.default_rng(3)
    with pytest.raises(RigError) as err:
        for _ in range(steps):
            obs.append(rig.step(rng.uniform(-1, 1, (1, 2)) * 0.5 + 0.5))
    return obs, err.value


FAULTS = {
    "drop-out": (Fault("drop", direction="out", probability=1.0), r"no .* within"),
    "drop-in": (Fault("drop", direction="in", probability=0.3, seed=2), r"within|error:|garbled|from its target"),
    "garble-out": (Fault("garble", direction="out", probability=0.2, seed=1), r"garbled"),
    "garble-in": (Fault("garble", direction="in", probability=0.05, seed=4), r"error:|garbled|from its target|ALARM|within"),
    "stall": (Fault("stall"), r"stalled"),
    "disconnect": (Fault("disconnect"), r"lost the port"),
    "error": (Fault("error", code=20), r"error:20 \(unsupported G-code command\)"),
    "slow": (Fault("slow", delay=5.0), r"no .* within"),
}


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_each_fault_ends_in_a_stopped_gantry_and_one_clear_error(make_bench, open_rig, kind):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.3]]), seed=1)
    before = [rig.step(np.array([[1.0, 0.5]])) for _ in range(5)]
    kept = list(rig.log)
    fault, pattern = FAULTS[kind]
    fault.at_line = len(b.device.lines) + 1
    b.device.inject(fault)
    after, err = _episode_until_error(rig)
    assert re.search(pattern, str(err)), str(err)
    t_fault = fault.fired_at
    assert t_fault is not None
    b.device.advance(3.0)
    assert not b.device.moving, f"gantry still moving after {kind}"
    if kind not in ("disconnect", "drop-in", "garble-in"):    # (a lossy input link may eat the reset after the hold)
        assert not b.device.state.startswith("Hold"), "the gantry was left suspended in feed hold"
    assert rig.log[: len(kept)] == kept and len(before) == 5 and all(o.eyes.shape == (1, 2) for o in before + after)
    with pytest.raises(RigError, match="stopped after a fault"):
        rig.step(np.zeros((1, 2)))
    rig.close()
    rig.close()


def test_an_alarm_mid_episode_is_reported_by_name_and_stops_the_gantry(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    for _ in range(3):
        rig.step(np.array([[1.0, 1.0]]))
    b.device.inject(Fault("alarm", code=1, at_line=len(b.device.lines) + 1))
    with pytest.raises(GrblAlarm, match=r"ALARM:1 hard limit"):
        for _ in range(10):
            rig.step(np.array([[1.0, 1.0]]))
    assert b.device.state == "Alarm" and not b.device.moving
    assert "ALARM:1 hard limit" in rig.fault


@pytest.mark.parametrize("mode", ["stepped", "continuous"])
def test_the_watchdog_stops_the_gantry_when_the_controller_stops_calling(make_bench, open_rig, mode):
    """Jogging: jog cancel; idle after a stepped move: nothing (a feed hold while idle would suspend GRBL)."""
    b = make_bench()
    rig = open_rig(b, watchdog_timeout=0.2, mode=mode)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    rig.step(np.array([[1.0, 1.0]]))
    rig.step(np.array([[1.0, 1.0]]))
    n = len(b.device.realtime)
    time.sleep(0.6)
    sent = [byte for _, byte in b.device.realtime[n:]]
    assert (0x85 in sent) == (mode == "continuous") and ord("!") not in sent
    assert not b.device.state.startswith("Hold")
    with pytest.raises(RigError, match="watchdog"):
        rig.step(np.array([[1.0, 1.0]]))


def test_polarity_reversal_swaps_the_sign_of_the_motor_outputs(make_bench, open_rig):
    b1, b2 = make_bench(), make_bench()
    plain, reversed_ = open_rig(b1), open_rig(b2, polarity_reversal=True)
    for rig in (plain, reversed_):
        rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
        for _ in range(3):
            rig.step(np.array([[1.0, 0.5]]))
    p, q = plain.poses()[0], reversed_.poses()[0]
    assert p[0] > 0.03 and q[0] < -0.03 and p[2] * q[2] < 0


def test_the_virtual_body_stops_at_the_wall_and_its_bumper_reads_contact(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.5, 0.0, 0.0]]), seed=1)
    for _ in range(40):
        obs = rig.step(np.array([[1.0, 1.0]]))
    x, y, _ = rig.poses()[0]
    assert math.hypot(x, y) == pytest.approx(1.0 - rig.params.radius, abs=1e-6)
    assert obs.touch[0, 0] == 1.0 and obs.touch[0, 1] == 0.0
    assert obs.touch[0, 2] == 1.0 and obs.touch[0, 3] == 1.0       # front whiskers feel the wall


def test_stepped_moves_land_on_the_target_the_log_records(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 1.0]]), seed=1)
    for _ in range(5):
        rig.step(np.array([[0.6, 1.0]]))
    rec = rig.log[-1]
    assert np.allclose(b.device.physical_position()[:2], rec.sent, atol=1e-3)
    assert np.allclose(rig.cal.arena.to_machine(rig.poses()[0, :2]), rec.sent, atol=1e-3)


def test_close_parks_the_carriage_inside_the_limits_and_is_idempotent(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.3, -0.2, 0.0]]), seed=1)
    rig.step(np.array([[1.0, 1.0]]))
    rig.close()
    rig.close()
    assert np.allclose(b.device.physical_position()[:2], rig.cal.gantry.park, atol=1e-3)
    assert b.device.state == "Idle"
    with pytest.raises(RigError, match="closed"):
        rig.reset(cylinder(), PAIRED, np.zeros((1, 3)))
