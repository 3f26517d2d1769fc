"""The simulated GRBL 1.1h device, driven through its wire only."""

from __future__ import annotations

import pytest

from sim.gantry.device import BANNER, Fault, GrblDevice, MachineConfig, SimClock


def _device(**kw) -> GrblDevice:
    d = GrblDevice(MachineConfig(homing=False, **kw), SimClock())
    d.transmit()
    return d


def _say(d: GrblDevice, text: str) -> list[str]:
    return d.exchange(text)


def test_power_on_prints_the_banner_and_demands_homing():
    d = GrblDevice(MachineConfig(), SimClock())
    out = d.transmit().decode()
    assert BANNER in out and "[MSG:'$H'|'$X' to unlock]" in out
    assert _say(d, "G1 X1 F100\n") == ["error:9"]
    assert _say(d, "$X\n") == ["[MSG:Caution: Unlocked]", "ok"]


def test_a_move_takes_the_time_of_its_trapezoid():
    d = _device(accel=(800.0, 800.0, 100.0))
    assert _say(d, "G90 G1 X100 F6000\n") == ["ok"]          # 100 mm at 100 mm/s, 800 mm/s^2
    d.advance(1.10)
    assert d.state == "Run"
    d.advance(0.04)
    assert d.state == "Idle" and d.machine_position()[0] == 100.0


def test_status_reports_follow_grbl_1_1_format():
    d = _device()
    first = _say(d, "?")[0]
    assert first == "<Idle|MPos:0.000,0.000,0.000|FS:0,0|WCO:0.000,0.000,0.000>"
    _say(d, "$10=3\n")
    assert _say(d, "?")[0].startswith("<Idle|MPos:0.000,0.000,0.000|Bf:15,128|FS:0,0")


def test_a_target_outside_the_travel_raises_alarm_2_and_locks_until_reset():
    d = _device()
    assert _say(d, "G0 X601\n") == ["ALARM:2", "[MSG:Reset to continue]"]
    assert d.state == "Alarm" and _say(d, "G0 X1\n") == []
    out = _say(d, "\x18")
    assert BANNER in out and "[MSG:'$H'|'$X' to unlock]" in out


def test_a_jog_outside_the_travel_is_refused_with_error_15():
    d = _device()
    assert _say(d, "$J=G91 X-5 F100\n") == ["error:15"]
    assert d.state == "Idle"


def test_with_soft_limits_off_the_hard_limit_switch_trips_alarm_1():
    d = _device(soft_limits=False)
    _say(d, "G0 X590\n")
    d.advance(7.0)
    _say(d, "G0 X620\n")
    d.advance(1.0)
    out = [s for s in d.transmit().decode().split("\r\n") if s]
    assert "ALARM:1" in out and d.state == "Alarm"
    assert "Pn:X" in _say(d, "?")[0]


def test_reset_while_moving_is_alarm_3():
    d = _device()
    _say(d, "G1 X200 F3000\n")
    d.advance(0.2)
    assert _say(d, "\x18")[0] == "ALARM:3"
    assert d.alarm == 3


def test_feed_hold_decelerates_to_hold_0():
    d = _device()
    _say(d, "G1 X200 F6000\n")
    d.advance(0.5)
    _say(d, "!")
    assert d.state == "Hold:1"
    d.advance(0.5)
    assert d.state == "Hold:0" and not d.moving


def test_bytes_beyond_the_128_byte_buffer_are_lost_and_counted():
    d = _device()
    d.receive(b"G4 P10\n")
    for _ in range(15):
        d.receive(b"G4 P1\n")          # the planner fills; lines wait in the buffer
    d.receive(b"G1 X1 F100 " + b" " * 200 + b"\n")
    assert d.overflows > 0


def test_every_byte_and_line_received_is_recorded_with_its_time():
    d = _device()
    d.advance(1.5)
    _say(d, "G1 X5 F600\n?")
    assert d.received.endswith(b"G1 X5 F600\n?")
    assert d.lines[-1] == (1.5, "G1 X5 F600") and d.realtime[-1] == (1.5, ord("?"))


def test_a_stall_freezes_the_carriage_while_the_firmware_still_says_run():
    d = _device()
    _say(d, "G1 X100 F6000\n")
    d.advance(0.3)
    d.inject(Fault("stall"))
    x = d.physical_position()[0]
    d.advance(2.0)
    assert d.state == "Run" and d.physical_position()[0] == x


def test_a_disconnect_makes_the_wire_fail_but_the_machine_finishes_its_move():
    d = _device()
    _say(d, "G1 X10 F6000\n")
    d.inject(Fault("disconnect"))
    with pytest.raises(OSError):
        d.receive(b"?")
    d.advance(1.0)
    assert d.physical_position()[0] == 10.0 and not d.moving


def test_an_error_fault_answers_the_next_line_with_its_code():
    d = _device()
    d.inject(Fault("error", code=33, at_line=2))
    assert _say(d, "G90\n") == ["ok"]
    assert _say(d, "G1 X1 F100\n") == ["error:33"]


def test_slow_answers_arrive_after_the_delay():
    d = _device()
    d.inject(Fault("slow", delay=0.5))
    assert _say(d, "G90\n") == []
    d.advance(0.5)
    assert d.transmit() == b"ok\r\n"
