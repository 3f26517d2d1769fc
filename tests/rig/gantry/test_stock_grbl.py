"""The gantry on a stock grbl 1.1h (issue 15): one test per numbered point, each failing on the
client that assumed positive machine space, fixed deadlines and feed hold on every stop."""

from __future__ import annotations

import logging
import math
import os
import re
import signal

import numpy as np
import pytest
import serial

import sim.gantry as sg  # noqa: F401  (registers the mockgrbl:// URLs)
from calibration.gantry import probe_travel
from rig.gantry import open_gantry_rig
from rig.gantry.grbl import GrblClient, RigError, parse_status
from rig.interface import Optics
from rig.scene import cylinder
from sim.gantry.device import Fault, MachineConfig

from .conftest import small_bench_config

PAIRED = Optics.paired(math.pi / 4, math.pi / 5)


def _client(bench) -> GrblClient:
    c = GrblClient(serial.serial_for_url(f"mockgrbl://{bench.name}", timeout=0), port=bench.name)
    c.connect(home=True)
    return c


def _g53_targets(device, since: int = 0) -> np.ndarray:
    out = []
    for _, s in device.lines[since:]:
        if "G53" in s:
            out.append([float(re.search(rf"{a}(-?[\d.]+)", s).group(1)) for a in "XY"])
    return np.array(out)


# 1 -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("machine", [MachineConfig(), MachineConfig(force_origin=True, homing_dir_mask=3),
                                     MachineConfig(homing_dir_mask=1)], ids=["default", "force-origin", "x-homes-negative"])
def test_1_targets_are_machine_coordinates_inside_the_conventions_machine_space(make_bench, open_rig, machine):
    """Stock 1.1h homes to -pull-off and its space is [-travel, 0]; force-origin and $23 change it."""
    b = make_bench(small_bench_config(machine=machine))
    rig = open_rig(b)
    n = len(b.device.lines)
    rig.reset(cylinder(), PAIRED, np.array([[0.3, -0.2, 0.0]]), seed=1)
    for _ in range(10):
        rig.step(np.array([[1.0, 0.6]]))
    xy = _g53_targets(b.device, n)
    lo, hi = b.device.machine_space()
    assert len(xy) == 11 and np.all(xy >= lo[:2]) and np.all(xy <= hi[:2]) and b.device.alarm is None
    table = b.device.physical_position()[:2]           # where the camera sees it, in the table frame
    assert np.allclose(table, rig.log[-1].sent, atol=0.01)


# 2 -------------------------------------------------------------------------------------------


def test_2_an_interrupted_travel_probe_leaves_grbl_homed_with_its_settings_restored(make_bench):
    """Ctrl-C during the crawl: stopped, reset, homed again, $20 and $21 as they were; the probe's
    reset after ALARM:1 waits for [MSG:Reset to continue]."""
    b = make_bench(small_bench_config(machine=MachineConfig(limit_switches=(400.0, 590.0, 200.0))))
    c = _client(b)
    settings = c.read_settings()
    assert probe_travel(c, settings, 0) == pytest.approx(400.0, abs=0.1)
    resets = [t for t, byte in b.device.realtime if byte == 0x18]
    assert resets, "no reset after the hard-limit alarm"
    calls = {"n": 0}
    wait = c.wait_idle

    def interrupted(*a, **kw):
        calls["n"] += 1
        if calls["n"] == 2:                             # the slow crawl towards the far switch
            c.sleep_until(c.clock.now() + 1.0)
            raise KeyboardInterrupt
        return wait(*a, **kw)

    c.wait_idle = interrupted
    with pytest.raises(KeyboardInterrupt):
        probe_travel(c, settings, 1)
    c.wait_idle = wait
    assert b.device.settings[20] == 1 and b.device.settings[21] == 1
    assert b.device.state == "Idle" and b.device.alarm is None
    c.close()


# 3 -------------------------------------------------------------------------------------------


def test_3_a_slow_machine_gets_a_deadline_from_distance_feed_and_acceleration(make_bench):
    """600 mm/min: a 500 mm move takes 50 s, past the old fixed 20 s deadline."""
    b = make_bench(small_bench_config(machine=MachineConfig(max_rate=(600.0, 600.0, 600.0), homing_seek=6000.0)))
    c = _client(b)
    t0 = c.clock.now()
    c.move_to(50.0, 550.0, 6000.0)
    expected = c._pending_expected
    length = math.hypot(549.0, 49.0)
    speed = 10.0 * length / 549.0                       # $111 caps the Y component at 10 mm/s
    assert expected == pytest.approx(length / speed + speed / (800.0 * length / 549.0), rel=1e-3)
    c.wait_idle()
    assert 50.0 < c.clock.now() - t0 < 1.5 * expected + 2.0
    assert c.table_position() == (50.0, 550.0)
    c.close()


# 4 -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("report", [1, 0], ids=["MPos", "WPos"])
def test_4_a_work_offset_left_by_another_sender_does_not_move_the_carriage_off_its_targets(make_bench, open_rig, report):
    b = make_bench()
    b.device.exchange(f"$X\nG10 L2 P1 X-150 Y-75\n$10={report}\n")
    rig = open_rig(b)
    b.device.exchange("G92 X0 Y0\n")                    # a G92 too: GRBL clears it on the rig's reset
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    for _ in range(5):
        rig.step(np.array([[1.0, 1.0]]))
    assert np.allclose(b.device.physical_position()[:2], rig.log[-1].sent, atol=0.01)
    rig.close()


def test_4_a_machine_whose_offsets_changed_since_calibration_is_refused_saying_what_to_do(make_bench):
    from rig.commands.mock_gantry import gantry_calibration
    from rig.gantry.calibration import CalibrationError

    b = make_bench()
    cal = gantry_calibration(f"mockgrbl://{b.name}", f"sim://{b.name}", None)
    b.device.exchange("$X\nG10 L2 P1 X-10 Y-20\n")
    with pytest.raises(CalibrationError, match=r"work offset .* is now \(-10, -20, 0\).*`G10 L2 P1 X0 Y0 Z0`"):
        open_gantry_rig(f"mockgrbl://{b.name}", f"sim://{b.name}", cal)


# 5 -------------------------------------------------------------------------------------------


def test_5_a_fault_while_idle_sends_no_feed_hold_and_the_next_tool_finds_grbl_ready(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    rig.step(np.array([[1.0, 1.0]]))
    n = len(b.device.realtime)
    b.device.inject(Fault("error", code=20, at_line=len(b.device.lines) + 1))
    with pytest.raises(RigError, match="error:20"):
        rig.step(np.array([[1.0, 1.0]]))
    assert ord("!") not in [byte for _, byte in b.device.realtime[n:]]
    rig.close()
    assert b.device.state == "Idle"
    nxt = GrblClient(serial.serial_for_url(f"mockgrbl://{b.name}", timeout=0), port=b.name)
    assert nxt.read_settings()[130] == 600.0            # answered: not suspended in Hold:0
    nxt.close()


# 6 -------------------------------------------------------------------------------------------


def test_6_a_second_ctrl_c_during_the_stop_sequence_is_absorbed(make_bench, open_rig):
    """Ctrl-C mid-move, then Ctrl-C again while the feed hold decelerates: the fault is recorded,
    no reset mid-deceleration (no ALARM:3), and close() does not try to park."""
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    c = rig.client
    wait, hold_done = c.wait_idle, c._wait_hold_complete

    def first_ctrl_c(*a, **kw):
        c.sleep_until(c.clock.now() + 0.02)                # the carriage is under way
        raise KeyboardInterrupt

    def second_ctrl_c():
        os.kill(os.getpid(), signal.SIGINT)
        return hold_done()

    c.wait_idle, c._wait_hold_complete = first_ctrl_c, second_ctrl_c
    with pytest.raises(KeyboardInterrupt):
        rig.step(np.array([[1.0, 1.0]]))
    c.wait_idle, c._wait_hold_complete = wait, hold_done
    assert rig.fault == "interrupted during step 1"
    assert b.device.alarm is None and b.device.state == "Idle"      # held to a stop, then reset: position kept
    n = len(b.device.lines)
    rig.close()
    assert not [s for _, s in b.device.lines[n:] if "G53" in s]     # no park after the fault


# 7 -------------------------------------------------------------------------------------------


def test_7_status_is_polled_at_no_more_than_5_hz_during_a_long_move(make_bench):
    """interface.md: "We recommend querying Grbl for a ? real-time status report at no more than 5Hz"."""
    b = make_bench()
    c = _client(b)
    n = len(b.device.realtime)
    t0 = c.clock.now()
    c.move_to(10.0, 10.0, 3000.0)
    c.wait_idle()
    polls = [t for t, byte in b.device.realtime[n:] if byte == ord("?")]
    duration = c.clock.now() - t0
    assert duration > 10.0 and len(polls) <= 5 * duration * 0.5       # asleep for the move's expected time, then 5 Hz
    n, t0 = len(b.device.realtime), c.clock.now()
    c.jog_to(590.0, 590.0, 3000.0)                     # a jog: no expected time, polled all the way
    c.wait_idle()
    polls = [t for t, byte in b.device.realtime[n:] if byte == ord("?")]
    duration = c.clock.now() - t0
    assert duration > 10.0 and len(polls) <= 5 * duration + 2 and min(polls[i + 1] - polls[i] for i in range(len(polls) - 1)) > 0.19
    c.close()


def test_7_the_watchdog_gives_the_first_step_after_a_reset_a_grace_period(make_bench, open_rig):
    import time

    b = make_bench()
    rig = open_rig(b, watchdog_timeout=0.2)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    time.sleep(0.5)                                     # a cold first run compiling its kernels
    rig.step(np.array([[1.0, 1.0]]))
    time.sleep(0.5)
    with pytest.raises(RigError, match="watchdog"):
        rig.step(np.array([[1.0, 1.0]]))


def test_7_a_feed_hold_from_elsewhere_is_reported_as_a_feed_hold_not_a_stall(make_bench):
    b = make_bench()
    c = _client(b)
    c.move_to(10.0, 10.0, 3000.0)
    c.sleep_until(c.clock.now() + 1.0)
    b.device.receive(b"!")                              # the machine's hold button, or another sender
    with pytest.raises(RigError, match=r"feed hold \(Hold:0\)") as e:
        c.wait_idle()
    assert "stall" not in str(e.value)
    c.close()


def test_7_a_sim_camera_with_a_port_that_does_not_drive_its_bench_is_refused(make_bench):
    from rig.commands.mock_gantry import gantry_calibration

    a, other = make_bench(), make_bench()
    cal = gantry_calibration(f"mockgrbl://{a.name}", f"sim://{a.name}", None)
    with pytest.raises(RigError, match="does not drive its bench"):
        open_gantry_rig(f"mockgrbl://{a.name}", f"sim://{other.name}", cal)


def test_7_a_fault_ends_in_one_line_with_the_details_in_the_log(make_bench, open_rig, caplog):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    b.device.inject(Fault("stall", at_line=len(b.device.lines) + 1))
    with caplog.at_level(logging.INFO, logger="rig.gantry"):
        with pytest.raises(RigError) as e:
            for _ in range(20):
                rig.step(np.array([[1.0, 1.0]]))
        rig.close()
    assert "\n" not in str(e.value) and re.search(r"stalled .*; gantry stopped \(feed hold", str(e.value))
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING and r.name.startswith("rig.gantry")]
    assert [r for r in caplog.records if "stalled" in r.getMessage()]            # the details, for the run's log file


def test_7_a_lost_port_while_moving_says_the_feed_hold_could_not_be_sent(make_bench, open_rig):
    b = make_bench()
    rig = open_rig(b)
    rig.reset(cylinder(), PAIRED, np.array([[0.0, 0.0, 0.0]]), seed=1)
    b.device.inject(Fault("disconnect", at_time=b.clock.now() + 0.03))
    with pytest.raises(RigError) as e:
        rig.step(np.array([[1.0, 1.0]]))
    assert "could not send feed hold" in str(e.value) and "gantry stopped" not in str(e.value)


def test_7_grblhal_status_extensions_are_tolerated_but_garbage_is_not():
    hal = "<Idle|MPos:1.000,2.000,3.000,0.000|Bf:35,1023|FS:0,0|Pn:P|WCS:G54|H:1,7|A:S>"
    with pytest.raises(ValueError):
        parse_status(hal)                                # strict: GRBL 1.1 itself never sends these
    st = parse_status(hal, tolerant=True)
    assert st.mpos[:2] == (1.0, 2.0) and dict(st.extra) == {"WCS": "G54", "H": "1,7"} and st.accessories == "S"
    for bad in ("<Idle|MPos:nan,1,2|FS:0,0>", "<Idle|FS:0,0>", "<Idle|MPos:1,2,3|%%:1>", "<Bogus|MPos:1,2,3>"):
        with pytest.raises(ValueError):
            parse_status(bad, tolerant=True)


def test_7_a_grblhal_banner_switches_the_client_to_tolerant_parsing():
    class Wire:
        """A grblHAL board that greets and answers one status report."""

        def __init__(self):
            self.out = bytearray(b"GrblHAL 1.1f ['$' or '$HELP' for help]\r\n")
            self.in_waiting = len(self.out)

        def read(self, n):
            data, self.out = bytes(self.out[:n]), self.out[n:]
            self.in_waiting = len(self.out)
            return data

        def write(self, data):
            if b"?" in data:
                self.out += b"<Idle|MPos:1.000,2.000,3.000|FS:0,0|WCS:G54>\r\n"
                self.in_waiting = len(self.out)

    c = GrblClient(Wire(), port="hal")
    st = c.status()
    assert c.tolerant and c.banner.startswith("GrblHAL") and st.position()[:2] == (1.0, 2.0)
