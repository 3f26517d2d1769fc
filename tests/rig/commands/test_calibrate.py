"""`rig calibrate` as a user runs it against the simulated gantry: every step end to end, answers
piped in, and bad input ending in one clear line and a non-zero exit."""

from __future__ import annotations

import itertools
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import sim.gantry as sg
from rig.cli import main
from rig.commands.mock_gantry import enable_simulated_gantry
from rig.gantry import open_gantry_rig
from calibration.file import read_sections
from rig.gantry.calibration import CalibrationError, load_calibration
from rig.interface import Optics
from rig.scene import cylinder
from sim.gantry.touchboard import mock_touch_board

_names = itertools.count()


def rig(*args, input: str | None = None) -> tuple[int, str, str]:
    """Run ``rig ARGS`` in this process (so tests can set up the simulated bench); (exit code, stdout, stderr)."""
    with CliRunner().isolation(input=input) as (out, err, _):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as e:
            code = e.code
        return code, out.getvalue().decode(), err.getvalue().decode()


@pytest.fixture
def bench():
    made = []

    def make(config: sg.BenchConfig | None = None):
        enable_simulated_gantry()
        name = f"clical{next(_names)}"
        made.append(name)
        b = sg.new_bench(name, config or sg.BenchConfig(mirror=sg.MirrorGeometry().sized(320, 240)))
        return b, f"mockgrbl://{name}", f"sim://{name}"

    yield make
    for n in made:
        sg.drop_bench(n)


def _cone(b) -> list:
    g = b.config.mirror
    return ["--half-angle", math.degrees(g.half_angle), "--focal-px", g.focal_px]


def test_every_step_runs_end_to_end_and_the_gantry_backend_takes_the_file(bench, tmp_path):
    b, port, cam = bench()
    mock_touch_board(b.name, fresh=True)
    path = tmp_path / "rig.toml"
    steps = [["mirror", "--camera", cam, *_cone(b)], ["gantry", "--port", port, "--camera", cam, "--view-distance", 100],
             ["touch", "--port", f"mocktouch://{b.name}"], ["brightness", "--camera", cam]]
    for i, step in enumerate(steps):
        code, out, err = rig("calibrate", *step, "--calibration", path, "--rig-id", "bench-7", "--yes")
        assert code == 0, err
        assert out.splitlines()[-1].startswith("complete:" if i == len(steps) - 1 else "still to run:")
    assert (tmp_path / "rig-mirror.png").exists()
    cal = load_calibration(path)
    assert cal.rig_id == "bench-7" and len(cal.touch.channels) == 8
    g = b.config.mirror
    assert math.dist(cal.mirror.centre, g.centre) < 1.0 and abs(cal.mirror.outer_radius - g.outer_radius) < 2.0
    assert cal.brightness.dark == pytest.approx(g.dark, abs=1.5) and cal.brightness.bright == pytest.approx(g.bright, abs=1.5)
    assert 0 < cal.gantry.soft_min[0] < cal.gantry.soft_max[0] < b.config.machine.travel[0]
    r = open_gantry_rig(port, cam, cal, touch_port=f"mocktouch://{b.name}")
    try:
        obs = r.reset(cylinder(), Optics.paired(math.pi / 4, math.pi / 5), np.zeros((1, 3)))
        assert obs.eyes.shape == (1, 2) and obs.touch.shape == (1, 6)
    finally:
        r.close()
    b.device.settings[101] = 81.0                  # someone re-tuned the machine since: the file is stale
    with pytest.raises(CalibrationError, match=r"stale: .*\$101=81.*re-run `rig calibrate gantry`"):
        open_gantry_rig(port, cam, load_calibration(path))


def test_answers_piped_in_correct_a_mis_set_steps_per_mm(bench, tmp_path):
    machine = sg.MachineConfig(true_steps_per_mm=(80.8, 80.0, 400.0))
    b, port, cam = bench(sg.BenchConfig(machine=machine))
    path = tmp_path / "rig.toml"
    code, out, err = rig("calibrate", "mirror", "--camera", cam, *_cone(b), "--calibration", path, input="\n")
    assert code == 0, err
    # Enter (target laid), yes (set $100), yes (probe the travel)
    code, out, err = rig("calibrate", "gantry", "--port", port, "--camera", cam, "--calibration", path, input="\ny\ny\n")
    assert code == 0, err
    x_lines = [ln for ln in out.splitlines() if ln.startswith("X: asked")]
    assert len(x_lines) == 2 and re.search(r"error -(0\.9|1\.0)", x_lines[0])     # found 1 % short, then corrected
    assert re.search(r"Set \$100 from 80 to 80\.[6-9]\d*\?", out)
    with pytest.raises(CalibrationError, match="no \\[brightness\\] section; re-run `rig calibrate brightness`"):
        load_calibration(path)                                           # not whole yet: the backend refuses it
    steps = read_sections(path)[1]["gantry"].steps_per_mm
    assert steps[0] == pytest.approx(80.8, rel=0.005) and steps[1] == pytest.approx(80.0, rel=0.005)
    assert b.device.settings[100] == pytest.approx(steps[0])


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rig"), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("args,answers,message", [
    (["mirror", "--camera", "/no/such/camera.avi", "--half-angle", "60", "--focal-px", "180"], None, "no such file"),
    (["mirror", "--camera", "{cam}"], None, "needs --half-angle"),
    (["mirror", "--camera", "{cam}", "--marker", "1,2"], None, "X,Y,HEIGHT"),
    (["mirror", "--camera", "{cam}", "--marker", "200,200,70"], None, "--marker needs --port"),
    (["mirror", "--camera", "{cam}", "--half-angle", "60"], "\n", "camera's height above the apex"),
    (["mirror", "--camera", "{cam}", "--half-angle", "60", "--focal-px", "180"], "", "aborted"),
    (["gantry", "--port", "/dev/no-such-gantry"], None, "gantry port /dev/no-such-gantry"),
    (["gantry", "--port", "{port}"], "maybe\n", "answer 'maybe'"),
    (["gantry", "--port", "{port}", "--camera", "{cam}"], None, "no [mirror] section yet; run `rig calibrate mirror` first"),
    (["gantry", "--port", "{port}", "--target", "nowhere"], None, "--target"),
    (["touch", "--port", "/dev/no-such-board"], None, "touch board /dev/no-such-board"),
    (["touch", "--port", "mocktouch://x", "--layout", "bumper@up"], None, "touch layout"),
    (["brightness", "--camera", "{cam}"], None, "no [mirror] section yet"),
])
def test_bad_input_ends_in_one_clear_line_and_a_nonzero_exit(bench, tmp_path, args, answers, message):
    b, port, cam = bench()
    args = [a.format(port=port, cam=cam) for a in args]
    yes = [] if answers is not None else ["--yes"]
    code, out, err = rig("calibrate", *args, "--calibration", tmp_path / "rig.toml", *yes, input=answers)
    assert code != 0
    assert message in one_line(err)
    assert not (tmp_path / "rig.toml").exists()


def test_the_installed_command_reports_a_missing_camera_in_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "calibrate", "brightness", "--camera", "7",
                        "--calibration", str(tmp_path / "none.toml")], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "no [mirror] section yet" in one_line(r.stderr)


# ---------------------------------------------------------------------------- stock grbl 1.1h, both conventions

CONVENTIONS = {
    "default": sg.MachineConfig(),                                     # machine space [-travel, 0], homing to +X +Y
    "force-origin": sg.MachineConfig(force_origin=True, homing_dir_mask=3),   # [0, travel], homing to -X -Y
}


def _stock_bench(bench, convention: str):
    """A stock grbl 1.1h bench ($20=1, $22=1) that another sender homed and left a G54 offset on."""
    b, port, cam = bench(sg.BenchConfig(machine=CONVENTIONS[convention], mirror=sg.MirrorGeometry().sized(160, 120)))
    assert b.device.settings[20] == 1 and b.device.settings[22] == 1
    assert b.device.exchange("$X\nG10 L2 P1 X-120.5 Y-80 Z-3\n")[-1] == "ok"    # G54 stays in GRBL's EEPROM
    return b, port, cam


def _optics_sections(b, path) -> None:
    """The [mirror] and [brightness] sections from the bench's truth (their own steps are tested above)."""
    from rig.gantry.calibration import dumps_toml

    t = sg.bench_calibration_table(b.name)
    path.write_text(dumps_toml({k: t[k] for k in ("format", "rig_id", "date", "mirror", "brightness")}))


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_calibrate_gantry_then_evolve_run_end_to_end_in_each_convention(bench, tmp_path, convention):
    """Point 1 and 4 of issue 15: on stock grbl 1.1h (soft limits on, homing on, a G54 offset set
    beforehand) the travel is probed, the convention and offset recorded, and a run goes through."""
    b, port, cam = _stock_bench(bench, convention)
    path = tmp_path / "rig.toml"
    _optics_sections(b, path)
    code, out, err = rig("calibrate", "gantry", "--port", port, "--probe-travel", "--calibration", path, "--yes")
    assert code == 0, err
    want = "force-origin" if convention == "force-origin" else "default (negative space)"
    assert f"coordinate convention: {want}" in out and "X far switch: " in out
    cal = load_calibration(path)
    assert cal.gantry.force_origin == (convention == "force-origin") and cal.gantry.work_offset == (-120.5, -80.0, -3.0)
    assert b.device.settings[20] == 1 and b.device.settings[21] == 1      # the probe left GRBL's settings as they were
    n = len(b.device.lines)
    code, out, err = rig("evolve", "--backend", "gantry", "--port", port, "--camera", cam, "--calibration", path,
                         "--population", 2, "--generations", 1, "--trials", 1, "--steps", 20, "--out", tmp_path / "run",
                         "--quiet")
    assert code == 0, err
    assert len((tmp_path / "run" / "fitness.csv").read_text().splitlines()) == 2
    lo, hi = b.device.machine_space()
    moves = [s for _, s in b.device.lines[n:] if "G53" in s]
    assert moves and b.device.alarm is None
    for s in moves:                                   # every target in machine coordinates, inside GRBL's machine space
        x, y = (float(re.search(rf"{a}(-?[\d.]+)", s).group(1)) for a in "XY")
        assert lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1], s

    # refused, in one line saying what to do: the offset changed since calibration ...
    b.device.exchange("G10 L2 P1 X0 Y0 Z0\n")
    code, out, err = rig("evolve", "--backend", "gantry", "--port", port, "--camera", cam, "--calibration", path,
                         "--population", 2, "--generations", 1, "--trials", 1, "--steps", 5, "--out", tmp_path / "run2")
    assert code != 0 and "G10 L2 P1 X-120.5 Y-80 Z-3" in one_line(err)
    # ... or the machine's convention is not the one calibrated
    other = "default" if convention == "force-origin" else "force-origin"
    sg.new_bench(b.name, sg.BenchConfig(machine=CONVENTIONS[other], mirror=sg.MirrorGeometry().sized(160, 120)))
    sg.bench(b.name).device.exchange("$X\nG10 L2 P1 X-120.5 Y-80 Z-3\n")
    code, out, err = rig("evolve", "--backend", "gantry", "--port", port, "--camera", cam, "--calibration", path,
                         "--population", 2, "--generations", 1, "--trials", 1, "--steps", 5, "--out", tmp_path / "run3")
    assert code != 0 and "coordinate convention" in one_line(err) and "re-run `rig calibrate gantry`" in err


def test_calibrate_gantry_refuses_in_one_line_a_carriage_left_on_a_far_switch(bench, tmp_path):
    """Homing from a far switch (the same pin as the home switch) fails with ALARM:8: the tool says how to get off it."""
    b, port, cam = bench(sg.BenchConfig(machine=sg.MachineConfig(start_position=(-3.0, 300.0, 50.0))))
    code, out, err = rig("calibrate", "gantry", "--port", port, "--calibration", tmp_path / "rig.toml", "--yes")
    assert code != 0 and "ALARM:8" in one_line(err) and "far limit switch" in err
    assert b.device.settings[20] == 1 and b.device.state == "Alarm"
