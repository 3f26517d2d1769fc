"""The simulated grbl 1.1h device, driven through its wire only: each behaviour pinned byte by byte.

Each test's docstring cites the firmware's source or documentation (gnea/grbl, 1.1h) it
was written from, so the mock cannot drift from the firmware without a test failing.
"""

from __future__ import annotations

import pytest

from sim.gantry.device import BANNER, Fault, GrblDevice, MachineConfig, SimClock

UNLOCK = "[MSG:'$H'|'$X' to unlock]"


def _device(**kw) -> GrblDevice:
    kw.setdefault("start_position", (0.0, 0.0, 0.0))
    d = GrblDevice(MachineConfig(homing=False, **kw), SimClock())
    d.transmit()
    return d


def _homed(**kw) -> GrblDevice:
    d = GrblDevice(MachineConfig(**kw), SimClock())
    d.transmit()
    d.receive(b"$H\n")
    d.advance(30.0)
    assert d.transmit().decode().endswith("ok\r\n") and d.state == "Idle"
    return d


def _say(d: GrblDevice, text: str) -> list[str]:
    return d.exchange(text)


def _after(d: GrblDevice, dt: float) -> list[str]:
    d.advance(dt)
    return [s for s in d.transmit().decode().split("\r\n") if s]


# ---------------------------------------------------------------------------- power-up and reset


def test_power_on_prints_the_banner_and_demands_homing():
    """main.c HOMING_INIT_LOCK: with $22=1 power-up is an alarm; protocol.c prints [MSG:'$H'|'$X' to unlock];
    G-code in alarm is error:9 (protocol.c STATUS_SYSTEM_GC_LOCK)."""
    d = GrblDevice(MachineConfig(), SimClock())
    assert d.transmit() == b"\r\nGrbl 1.1h ['$' for help]\r\n[MSG:'$H'|'$X' to unlock]\r\n"
    assert _say(d, "G1 X1 F100\n") == ["error:9"]
    assert _say(d, "$X\n") == ["[MSG:Caution: Unlocked]", "ok"]


def test_a_reset_while_idle_prints_only_the_banner():
    """main.c keeps sys.state across a soft reset; the unlock message is printed only in alarm
    (protocol_main_loop: `if (sys.state & (STATE_ALARM | STATE_SLEEP))`)."""
    d = _homed()
    assert _say(d, "\x18") == [BANNER]
    assert d.state == "Idle"


def test_reset_while_moving_is_alarm_3_then_the_banner_half_a_second_later():
    """motion_control.c mc_reset: a reset in a cycle sets EXEC_ALARM_ABORT_CYCLE; report.c
    report_alarm_message waits delay_ms(500) after ALARM:N before the reset proceeds."""
    d = _homed()
    _say(d, "G1 X-200 F3000\n")
    d.advance(0.2)
    assert _say(d, "\x18") == ["ALARM:3"]
    assert _after(d, 0.49) == []
    assert _after(d, 0.02) == [BANNER, UNLOCK]
    assert d.state == "Alarm"


# ---------------------------------------------------------------------------- conventions


def test_default_convention_homes_to_minus_pull_off_in_negative_space():
    """limits.c limits_go_home: without HOMING_FORCE_SET_ORIGIN, $23 bit clear sets
    -homing_pulloff; system_check_travel_limits: machine space is [-max_travel, 0]."""
    d = _homed()
    assert _say(d, "?")[0].startswith("<Idle|MPos:-1.000,-1.000,-1.000|")
    assert _say(d, "$I\n") == ["[VER:1.1h.20190825:]", "[OPT:V,15,128]", "ok"]
    assert _say(d, "G0 X-599\n") == ["ok"]
    assert _say(d, "G0 X1\n") == ["ALARM:2"]


def test_a_negative_homing_direction_homes_to_pull_off_minus_travel():
    """limits.c: with $23 bit set, set_axis_position = max_travel + homing_pulloff (max_travel stored negative)."""
    d = _homed(homing_dir_mask=1, start_position=(300.0, 300.0, 50.0))
    assert _say(d, "?")[0].startswith("<Idle|MPos:-599.000,-1.000,-1.000|")


def test_force_origin_homes_to_zero_and_reports_z_in_the_build_options():
    """limits.c HOMING_FORCE_SET_ORIGIN sets 0; system.c: then an axis homing to its negative end
    ($23 bit set) has space [0, max_travel]; build_option_codes_en_US.csv: Z = homing force origin."""
    d = _homed(force_origin=True, homing_dir_mask=3)
    assert _say(d, "?")[0].startswith("<Idle|MPos:0.000,0.000,0.000|")
    assert _say(d, "$I\n")[1] == "[OPT:VZ,15,128]"
    assert _say(d, "G0 X599 Y10\n") == ["ok"]
    assert _say(d, "G0 X-1\n") == ["ALARM:2"]


# ---------------------------------------------------------------------------- switches and homing


def test_homing_answers_no_status_until_the_cycle_ends_then_reports_before_ok():
    """limits.c limits_go_home: "No time to run protocol_execute_realtime() in this loop";
    mc_homing_cycle runs protocol_execute_realtime before the ok, serving the pending '?'."""
    d = GrblDevice(MachineConfig(), SimClock())
    d.transmit()
    assert _say(d, "$H\n?") == []
    out = _after(d, 30.0)
    assert out[0].startswith("<Home|MPos:-1.000,-1.000,-1.000") and out[1] == "ok"


def test_homing_from_the_far_switch_fails_with_alarm_8_and_resets_itself():
    """One limit pin per axis: the far switch reads as the home switch, the approach stops at once and
    the pull-off drives further into it; limits.c: "Limit switch still engaged after pull-off" =
    EXEC_ALARM_HOMING_FAIL_PULLOFF (8); report.c delays 500 ms; the $H line's ok; main.c's re-init banner."""
    d = GrblDevice(MachineConfig(start_position=(-2.5, 300.0, 50.0)), SimClock())   # the X far switch trips at -2
    d.transmit()
    assert "Pn:X" in _say(d, "?")[0]
    _say(d, "$H\n")
    out = _after(d, 5.0)
    assert out == ["ALARM:8", "ok", BANNER, UNLOCK]


def test_homing_without_a_switch_in_reach_fails_with_alarm_9():
    """limits.c: the search is 1.5 x max travel (HOMING_AXIS_SEARCH_SCALAR); "Limit switch not found
    during approach" = EXEC_ALARM_HOMING_FAIL_APPROACH (9)."""
    d = GrblDevice(MachineConfig(), SimClock())
    d.transmit()
    _say(d, "$130=100\n$131=100\n$132=100\n")      # switches 300 mm away, the search only 150 mm
    _say(d, "$H\n")
    assert _after(d, 10.0) == ["ALARM:9", "ok", BANNER, UNLOCK]


def test_a_far_switch_trips_alarm_1_critical_and_releasing_it_trips_again():
    """limits.c ISR: any pin change is a hard limit, "regardless if a limit switch is being disengaged";
    protocol.c: ALARM:1 is critical: [MSG:Reset to continue]; $21=0 turns the interrupt off (limits_init)."""
    d = _homed(soft_limits=False)
    _say(d, "G1 X-700 F3000\n")
    out = _after(d, 20.0)
    assert out == ["ALARM:1", "[MSG:Reset to continue]"]
    assert _say(d, "\x18") == [BANNER, UNLOCK]
    assert "Pn:X" in _say(d, "?")[0]
    _say(d, "$X\n")
    _say(d, "G91 G1 X5 F600\n")
    assert _after(d, 1.0) == ["ALARM:1", "[MSG:Reset to continue]"]     # the release is a pin change too
    _say(d, "\x18$21=0\n$X\nG91 G1 X5 F600\n")
    assert _after(d, 2.0) == [] and d.state == "Idle" and "Pn" not in _say(d, "?")[0]


# ---------------------------------------------------------------------------- alarms


def test_a_soft_limit_alarm_locks_out_status_and_drops_an_early_reset():
    """protocol.c: on a critical event (hard or soft limit) report.c waits 500 ms after ALARM:N,
    prints [MSG:Reset to continue], clears EXEC_RESET ("Disable any existing reset") and loops
    until a reset without serving status reports; lines get no reply."""
    d = _homed()
    assert _say(d, "G0 X10\n") == ["ALARM:2"]
    assert _say(d, "\x18?") == []                          # during the delay: the reset is dropped
    assert _after(d, 0.5) == ["[MSG:Reset to continue]"]
    assert _say(d, "?G0 X-10\n") == [] and d.state == "Alarm"
    assert _say(d, "\x18") == [BANNER, UNLOCK]
    assert _say(d, "?")[0].startswith("<Alarm|MPos:-1.000,")


def test_a_jog_outside_machine_space_is_refused_with_error_15():
    """jog.c: with soft limits on, system_check_travel_limits → STATUS_TRAVEL_EXCEEDED (15)."""
    d = _homed()
    assert _say(d, "$J=G91 X5 F100\n") == ["error:15"]
    assert d.state == "Idle"


# ---------------------------------------------------------------------------- holds and jogs


def test_feed_hold_while_idle_suspends_until_cycle_start():
    """protocol.c: "If IDLE, Grbl is not in motion. Simply indicate suspend state and hold is complete"
    (state HOLD); protocol_exec_rt_suspend blocks the main loop, so lines wait unanswered until '~'."""
    d = _homed()
    _say(d, "!")
    assert _say(d, "?")[0].startswith("<Hold:0|")
    assert _say(d, "$G\n") == []
    assert _after(d, 5.0) == []
    assert _say(d, "~") == ["[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]", "ok"]
    assert d.state == "Idle"


def test_feed_hold_decelerates_to_hold_0_and_a_reset_then_keeps_the_position():
    """commands.md (!): a controlled deceleration to a stop; mc_reset gives ALARM:3 only while moving
    or decelerating (sys.step_control EXECUTE_HOLD), not once the hold is complete."""
    d = _homed()
    _say(d, "G1 X-200 F6000\n")
    d.advance(0.5)
    _say(d, "!")
    assert d.state == "Hold:1"
    d.advance(0.5)
    assert d.state == "Hold:0" and not d.moving
    x = d.machine_position()[0]
    assert _say(d, "\x18") == [BANNER]
    assert d.state == "Idle" and d.machine_position()[0] == x


def test_jog_cancel_empties_the_planner_but_not_the_receive_buffer():
    """interface.md / protocol.c: jog cancel (0x85) decelerates and flushes the planner (plan_reset);
    a line still in the serial buffer is then executed."""
    d = _homed()
    out = _say(d, "".join(f"$J=G91 X-{i + 1} F600\n" for i in range(16)))
    assert out == ["ok"] * 15                              # the 16th waits in the receive buffer for planner room
    d.advance(0.1)
    assert _say(d, "\x85") == []                           # decelerating
    assert _after(d, 1.0) == ["ok"]
    assert d.state == "Jog" and d.machine_position()[0] < -3.0


def test_a_dwell_answers_ok_after_its_time():
    """gcode.c G4 → mc_dwell: protocol_buffer_synchronize, then delay_sec(P); the ok follows."""
    d = _homed()
    assert _say(d, "G4 P1.5\n") == []
    assert _after(d, 1.4) == []
    assert _after(d, 0.2) == ["ok"]


# ---------------------------------------------------------------------------- offsets


def test_work_offsets_g10_g92_g53_and_wco():
    """gcode.c: G10 L2 P1 writes G54 (EEPROM), G92 sets an offset cleared on reset (gcode.h: "Non-persistent.
    Cleared upon reset and boot"), G53 moves in machine coordinates; report.c: WPos = MPos - WCO with $10=0."""
    d = _homed()
    assert _say(d, "G10 L2 P1 X-300 Y-200\n") == ["ok"]
    assert "[G54:-300.000,-200.000,0.000]" in _say(d, "$#\n")
    assert _say(d, "G0 X10 Y10\n") == ["ok"]
    d.advance(10.0)
    assert d.machine_position()[:2].tolist() == [-290.0, -190.0]
    assert _say(d, "G53 G0 X-100 Y-100\n") == ["ok"]
    d.advance(10.0)
    assert d.machine_position()[:2].tolist() == [-100.0, -100.0]
    assert _say(d, "G92 X0 Y0\n") == ["ok"]
    assert "[G92:200.000,100.000,0.000]" in _say(d, "$#\n")
    _say(d, "$10=0\n")
    assert _say(d, "?")[0].startswith("<Idle|WPos:0.000,0.000,-1.000|FS:0,0|WCO:-100.000,-100.000,0.000>")
    _say(d, "\x18")
    params = _say(d, "$#\n")
    assert "[G92:0.000,0.000,0.000]" in params and "[G54:-300.000,-200.000,0.000]" in params
    assert _say(d, "G92.1\n") == ["ok"]


# ---------------------------------------------------------------------------- settings and system commands


def test_settings_and_dollar_dollar_are_refused_while_moving():
    """system.c: `$$` "Block during cycle" (error:8); storing a setting needs IDLE or ALARM (STATUS_IDLE_ERROR)."""
    d = _homed()
    _say(d, "G1 X-300 F3000\n")
    d.advance(0.2)
    assert _say(d, "$100=81\n") == ["error:8"]
    assert _say(d, "$$\n") == ["error:8"]
    assert _say(d, "$G\n")[1] == "ok"


def test_changing_steps_per_mm_rescales_the_position_not_the_carriage():
    """system.c system_convert_axis_steps_to_mpos: MPos = steps / steps_per_mm; the step count is kept."""
    d = _homed()
    _say(d, "G0 X-100\n")
    d.advance(5.0)
    before = d.physical_position()[0]
    assert _say(d, "$100=160\n") == ["ok"]
    assert d.machine_position()[0] == -50.0 and d.physical_position()[0] == before


def test_soft_limits_need_homing():
    """settings.c: $20=1 with homing disabled is STATUS_SOFT_LIMIT_ERROR (10)."""
    d = _device()
    assert _say(d, "$20=1\n") == ["error:10"]


def test_system_commands_help_startup_lines_check_mode_sleep_and_restore():
    """system.c system_execute_line: $ (help), $N, $C (check mode, reset when leaving), $SLP, $RST=."""
    d = _homed()
    assert _say(d, "$\n") == ["[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]", "ok"]
    assert _say(d, "$N\n") == ["$N0=", "$N1=", "ok"]
    assert _say(d, "$C\n") == ["[MSG:Enabled]", "ok"]
    assert _say(d, "G0 X-50\n") == ["ok"] and d.state == "Check"
    assert _say(d, "$C\n") == ["[MSG:Disabled]", "ok", BANNER]
    assert d.machine_position()[0] == -1.0
    assert _say(d, "$RST=#\n") == ["[MSG:Restoring defaults]", "ok", BANNER]
    assert _say(d, "$SLP\n") == ["ok", "[MSG:Sleeping]"]
    assert _say(d, "?")[0].startswith("<Sleep|")
    assert _say(d, "\x18") == [BANNER, UNLOCK]


# ---------------------------------------------------------------------------- motion, format, faults


def test_a_move_takes_the_time_of_its_trapezoid():
    d = _device(accel=(800.0, 800.0, 100.0))
    assert _say(d, "G90 G1 X100 F6000\n") == ["ok"]          # 100 mm at 100 mm/s, 800 mm/s^2
    d.advance(1.10)
    assert d.state == "Run"
    d.advance(0.04)
    assert d.state == "Idle" and d.machine_position()[0] == 100.0


def test_status_reports_follow_grbl_1_1_format():
    """interface.md: <State|MPos:...|Bf:...|FS:...|WCO:...>; Bf with $10 bit 1."""
    d = _device()
    first = _say(d, "?")[0]
    assert first == "<Idle|MPos:0.000,0.000,0.000|FS:0,0|WCO:0.000,0.000,0.000>"
    _say(d, "$10=3\n")
    assert _say(d, "?")[0].startswith("<Idle|MPos:0.000,0.000,0.000|Bf:15,128|FS:0,0")


def test_bytes_beyond_the_128_byte_buffer_are_lost_and_counted():
    d = _device()
    for _ in range(16):
        d.receive(b"G1 X100 F10\n")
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
