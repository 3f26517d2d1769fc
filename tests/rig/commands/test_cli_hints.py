"""The command line's small courtesies: --version, python -m rig, progress lines, hints that
name the right flag, a quiet camera error, and `rig devices`."""

import importlib.metadata
import os
import re
import subprocess
import sys

from click.testing import CliRunner

from rig.cli import cli

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]
TINY = ["--population", "4", "--trials", "1", "--steps", "20", "--seed", "2"]


def rig(*args, env=None, cwd=None):
    return subprocess.run(RIG + [str(a) for a in args], capture_output=True, text=True, timeout=120, env=env, cwd=cwd)


def test_version_and_python_dash_m_rig():
    version = importlib.metadata.version("toytown")
    r = rig("--version")
    m = subprocess.run([sys.executable, "-m", "rig", "--version"], capture_output=True, text=True, timeout=60)
    assert r.returncode == m.returncode == 0
    assert r.stdout.strip() == m.stdout.strip() == f"rig (toytown) {version}"


def test_redirected_each_generation_prints_one_plain_line_with_k_of_n(tmp_path):
    r = rig("evolve", *TINY, "--generations", "3", "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    gens = [ln for ln in r.stdout.splitlines() if ln.startswith("gen ")]
    assert [re.search(r"\((\d)/3\)", ln).group(1) for ln in gens] == ["1", "2", "3"]
    assert "left)" in gens[0] and "left" not in gens[-1]
    assert "gen" not in r.stderr and "[" not in r.stderr          # no progress bar when redirected
    assert "rig replay" in r.stdout.splitlines()[-1] and (tmp_path / "run/episodes/gen-0002.mcap").exists()


def test_after_record_none_the_closing_line_offers_no_replay(tmp_path):
    r = rig("evolve", *TINY, "--generations", "1", "--record", "none", "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    last = r.stdout.splitlines()[-1]
    assert "rig replay" not in last and "--record none" in last and "episodes/" not in last
    assert not list((tmp_path / "run").glob("episodes/*.mcap"))


def test_a_port_without_a_camera_names_the_camera(tmp_path):
    r = rig("evolve", "--backend", "gantry", "--port", "mockgrbl://hint", "--generations", "1", cwd=tmp_path)
    err = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(err) == 1
    assert "needs --camera" in err[0] and "--port" not in err[0]


def test_a_camera_that_does_not_open_is_one_line_without_opencvs_warnings(tmp_path):
    r = rig("evolve", "--backend", "gantry", "--port", "mockgrbl://nocam", "--camera", "9", "--generations", "1",
            cwd=tmp_path)
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rig: error: camera 9: OpenCV cannot open it"), r.stderr


def test_evolve_rerun_without_a_display_does_not_suggest_replays_flags(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = rig("evolve", *TINY, "--generations", "1", "--rerun", "--out", tmp_path / "run", env=env)
    err = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(err) == 1, r.stderr
    assert "--rerun spawn" in err[0] and "--rerun serve" in err[0] and "--save" not in err[0]
    # the failed start is undone: at most its log is left, and --out may start it again
    assert not (tmp_path / "run").exists() or {p.name for p in (tmp_path / "run").iterdir()} <= {"rig.log"}


class FakePort:
    def __init__(self, device, vid=None, pid=None, description="n/a", manufacturer=None, serial_number=None):
        self.device, self.vid, self.pid, self.description = device, vid, pid, description
        self.manufacturer, self.serial_number = manufacturer, serial_number


class FakeCapture:
    def __init__(self, index):
        self.index = index

    def isOpened(self):
        return self.index == 1

    def read(self):
        import numpy as np
        return True, np.full((480, 640, 3), 100, np.uint8)

    def getBackendName(self):
        return "V4L2"

    def release(self):
        pass


def test_devices_lists_serial_ports_and_cameras_with_what_each_looks_like(monkeypatch):
    import cv2
    from serial.tools import list_ports

    monkeypatch.setattr(list_ports, "comports", lambda: [
        FakePort("/dev/ttyUSB0", 0x1A86, 0x7523, "USB2.0-Serial", "QinHeng"), FakePort("/dev/ttyS0")])
    monkeypatch.setattr(cv2, "VideoCapture", FakeCapture)
    r = CliRunner().invoke(cli, ["devices", "--cameras", "3"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    usb = next(ln for ln in lines if "/dev/ttyUSB0" in ln)
    assert "CH340" in usb and "1a86:7523" in usb and "QinHeng" in usb
    assert "built-in serial port" in next(ln for ln in lines if "/dev/ttyS0" in ln)
    cams = [ln for ln in lines if "--camera" in ln and "sim://" not in ln]
    assert len(cams) == 1 and "--camera 1" in cams[0] and "640x480" in cams[0] and "V4L2" in cams[0]
    assert any("mockgrbl://NAME" in ln for ln in lines)
