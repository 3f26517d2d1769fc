"""`rig mock-gantry` serves the simulated device on a pty and prints its path."""

from __future__ import annotations

import signal
import subprocess
import sys

import serial


def test_rig_mock_gantry_prints_a_pty_a_grbl_client_can_use():
    from rig.gantry.grbl import GrblClient

    proc = subprocess.Popen([sys.executable, "-m", "rig.cli", "mock-gantry", "--name", "cmdtest", "--speed", "20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/")
        c = GrblClient(serial.Serial(path, 115200, timeout=0), port=path)
        settings = c.connect(home=True)
        assert c.banner.startswith("Grbl 1.1h") and settings[130] == 600.0
        c.move_to(5, 5, 12000)
        st = c.wait_idle(timeout=30)  # generous: a busy machine slows the mock's clock
        assert c.table_position(st) == (5.0, 5.0) and st.mpos[:2] == (-595.0, -595.0)
        c.close()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:  # it did not stop: killed, so no mock outlives the test
            proc.kill()
            proc.wait()
            raise
    assert proc.returncode == 0
