"""The pyserial URL handler mockgrbl://NAME."""

from __future__ import annotations

import pytest
import serial

import sim.gantry as sg


def test_two_opens_of_one_name_reach_the_same_machine():
    sg.new_bench("url1")
    a = serial.serial_for_url("mockgrbl://url1", timeout=0)
    a.write(b"$X\n")
    b = serial.serial_for_url("mockgrbl://url1", timeout=0)
    assert b.clock is sg.bench("url1").clock
    b.write(b"?")
    assert b"<Idle|" in a.read(a.in_waiting) + b.read(b.in_waiting)


def test_a_blocking_read_waits_in_simulated_time():
    sg.new_bench("url2")
    p = serial.serial_for_url("mockgrbl://url2", timeout=0.5)
    p.read(p.in_waiting)
    t0 = p.clock.now()
    assert p.read(10) == b""
    assert p.clock.now() - t0 >= 0.5


def test_an_unknown_option_is_refused():
    with pytest.raises(serial.SerialException, match="unknown option"):
        serial.serial_for_url("mockgrbl://url3?colour=red")


def test_a_pulled_cable_raises_serial_exception():
    b = sg.new_bench("url4")
    p = serial.serial_for_url("mockgrbl://url4", timeout=0)
    b.device.inject(sg.Fault("disconnect"))
    with pytest.raises(serial.SerialException, match="disconnected"):
        p.write(b"?")
