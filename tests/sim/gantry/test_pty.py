"""The simulated device served on a pseudo-terminal."""

from __future__ import annotations

import time

import serial

from sim.gantry.device import GrblDevice, MachineConfig, RealClock
from sim.gantry.pty import serve_pty


def test_a_serial_tool_on_the_pty_gets_the_banner_and_status():
    server = serve_pty(GrblDevice(MachineConfig(homing=False), RealClock()))
    try:
        port = serial.Serial(server.path, 115200, timeout=1)
        port.write(b"\x18")
        deadline = time.monotonic() + 2
        text = b""
        while b"<Idle" not in text and time.monotonic() < deadline:
            if b"Grbl 1.1h" in text:
                port.write(b"?")
            text += port.read(port.in_waiting or 1)
        assert b"Grbl 1.1h ['$' for help]" in text and b"<Idle|MPos:0.000,0.000,0.000" in text
        port.close()
    finally:
        server.close()
