"""The GRBL client against the simulated device: parsing, streaming, errors, alarms, deadlines."""

from __future__ import annotations

import itertools

import pytest
import serial

import sim.gantry as sg
from rig.gantry.grbl import (
    GrblAlarm, GrblClient, GrblError, GrblProtocolError, GrblTimeout, GrblTimeouts, parse_status,
)
from sim.gantry.device import Fault

_n = itertools.count()


@pytest.fixture
def client():
    name = f"grbl{next(_n)}"
    b = sg.new_bench(name)
    c = GrblClient(serial.serial_for_url(f"mockgrbl://{name}", timeout=0), port=name)
    c.connect(home=True)
    c.bench = b
    yield c
    sg.drop_bench(name)


def test_a_status_report_parses_into_every_field():
    st = parse_status("<Hold:1|WPos:1.000,-2.500,3.250|Bf:14,120|Ln:99|FS:1200,0|Pn:XZ|WCO:10.000,0.000,-1.000|Ov:110,100,90|A:SF>")
    assert (st.state, st.substate, st.wpos, st.planner_free, st.rx_free, st.line) == ("Hold", 1, (1.0, -2.5, 3.25), 14, 120, 99)
    assert (st.feed, st.spindle, st.pins, st.wco, st.overrides, st.accessories) == (1200.0, 0.0, "XZ", (10.0, 0.0, -1.0), (110, 100, 90), "SF")
    assert st.position() == (11.0, -2.5, 2.25)
    assert parse_status("<Idle|MPos:1.000,2.000,0.000|F:500>").feed == 500.0
    with pytest.raises(ValueError):
        parse_status("<Dancing|MPos:0,0,0>")


def test_connect_homes_and_reads_the_settings(client):
    assert client.banner == "Grbl 1.1h ['$' for help]"
    s = client.read_settings()
    assert s[100] == 80.0 and s[130] == 600.0 and s[22] == 1
    assert client.status().state == "Idle"
    assert "$H" in client.bench.device.lines_received()


def test_an_error_reply_names_its_code_and_the_line(client):
    with pytest.raises(GrblError, match=r"error:20 \(unsupported G-code command\) in reply to 'G7 X1'") as e:
        client.command("G7 X1")
    assert e.value.code == 20


def test_a_soft_limit_alarm_is_fatal_and_named(client):
    with pytest.raises(GrblAlarm, match=r"ALARM:2 soft limit") as e:
        client.command("G90 G1 X10 Y-10 F1000")
    assert e.value.code == 2 and client.bench.device.state == "Alarm"


def test_a_jog_beyond_the_travel_is_refused_with_error_15(client):
    with pytest.raises(GrblError, match="error:15"):
        client.command("$J=G90 G21 X10 Y-10 F1000")


def test_streaming_never_overflows_the_receive_buffer(client):
    dev = client.bench.device
    client.move_to(10, 10, 6000)
    client.wait_idle()
    peak = 0
    for i in range(60):
        client.jog_to(10 + i, 10 + (i % 7), 3000)
        peak = max(peak, client.in_flight)
    client.wait_acks(timeout=30)
    client.wait_idle()
    assert dev.overflows == 0 and 64 < peak <= 127      # several lines in flight, never more than the buffer
    assert client.table_position() == (69.0, 13.0)


def test_motion_waits_finish_at_the_target(client):
    client.move_to(120.5, 33.25, 6000)
    st = client.wait_idle()
    assert client.table_position(st) == (120.5, 33.25)
    assert st.mpos[:2] == (120.5 - 600, 33.25 - 600)      # default convention: machine space [-600, 0]


def test_a_garbled_reply_is_a_protocol_error(client):
    client.bench.device.inject(Fault("garble", direction="out", probability=1.0))
    with pytest.raises(GrblProtocolError, match="garbled"):
        client.status()


def test_a_silent_device_times_out_on_the_clients_clock(client):
    client.timeouts = GrblTimeouts(reply=0.5)
    client.bench.device.inject(Fault("drop", direction="out"))
    t0 = client.clock.now()
    with pytest.raises(GrblTimeout, match=r"no status report within 0.5 s"):
        client.status()
    assert 0.5 <= client.clock.now() - t0 < 0.6


def test_feed_hold_stops_a_move_and_cycle_start_resumes_it(client):
    dev = client.bench.device
    client.move_to(300, 0, 6000)
    client.sleep_until(client.clock.now() + 0.5)
    client.feed_hold()
    client.sleep_until(client.clock.now() + 0.5)
    st = client.status()
    assert st.state == "Hold" and st.substate == 0 and not dev.moving
    assert 300 < client.table_position(st)[0] < 599
    client.cycle_start()
    assert client.table_position(client.wait_idle())[0] == 300.0


def test_jog_cancel_stops_and_flushes_the_jog(client):
    client.jog_to(100, 599, 6000)
    client.wait_acks()
    client.sleep_until(client.clock.now() + 0.3)
    client.jog_cancel()
    st = client.wait_idle()
    assert 100 < client.table_position(st)[0] < 590
