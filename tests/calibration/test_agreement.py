"""After `rig calibrate` on the simulated gantry, the gantry's receptors read what the sim's do;
the same calibration with the mirror centre 20 px off does not: calibration matters."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from click.testing import CliRunner

import sim.gantry as sg
from rig.cli import main
from rig.commands.mock_gantry import enable_simulated_gantry
from rig.gantry import open_gantry_rig
from rig.gantry.calibration import load_calibration
from rig.interface import Optics, RobotParams
from rig.scene import cylinder
from sim.rig import SimRig


def rig(*args) -> tuple[int, str, str]:
    with CliRunner().isolation() as (out, err, _):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as e:
            code = e.code
        return code, out.getvalue().decode(), err.getvalue().decode()


MAPS = {
    "cone": lambda g: ["--half-angle", math.degrees(g.half_angle), "--camera-height", g.camera_height_mm,
                       "--rim-radius", g.rim_radius_mm],
    "marker": lambda g: ["--marker", "200,200,70", "--marker", "200,200,15"],
}


@pytest.fixture(scope="module", params=sorted(MAPS))
def calibrated(request, tmp_path_factory):
    """A fresh bench calibrated by `rig calibrate mirror`, `gantry`, `brightness` (truth never read)."""
    enable_simulated_gantry()
    name = f"agree-{request.param}"
    b = sg.new_bench(name, sg.BenchConfig(mirror=sg.MirrorGeometry(azimuth_offset=0.3)))
    port, cam = f"mockgrbl://{name}", f"sim://{name}"
    path = tmp_path_factory.mktemp(name) / "rig.toml"
    g = b.config.mirror
    for step in (["mirror", "--camera", cam, "--port", port, *MAPS[request.param](g)],
                 ["gantry", "--port", port, "--camera", cam], ["brightness", "--camera", cam]):
        if request.param == "cone" and step[0] == "mirror":
            step += ["--azimuth-offset", math.degrees(0.3)]          # the cone model takes it from the user
        code, out, err = rig("calibrate", *step, "--calibration", path, "--yes")
        assert code == 0, err
    yield b, load_calibration(path)
    sg.drop_bench(name)


def _poses(n, seed=1, reach=0.8):
    rng = np.random.default_rng(seed)
    r = reach * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, n)], axis=1)


def _eyes(bench, cal, optics, poses):
    gantry = open_gantry_rig(f"mockgrbl://{bench.name}", f"sim://{bench.name}", cal, params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    try:
        g = [gantry.reset(cylinder(), optics, p[None]).eyes[0] for p in poses]
        s = [sim.reset(cylinder(), optics, p[None]).eyes[0] for p in poses]
    finally:
        gantry.close()
    return np.array(g), np.array(s)


@pytest.mark.parametrize("acceptance", [math.pi / 4, math.pi / 3])
def test_after_calibration_the_gantry_receptors_agree_with_the_sim(calibrated, acceptance):
    bench, cal = calibrated
    g, s = _eyes(bench, cal, Optics.paired(acceptance, math.pi / 5), _poses(16))
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.2
    assert s.std() > 0.1


def test_with_the_centre_20_px_off_they_disagree(calibrated):
    bench, cal = calibrated
    c = cal.mirror.centre
    wrong = dataclasses.replace(cal, mirror=dataclasses.replace(cal.mirror, centre=(c[0] + 20.0, c[1])))
    g, s = _eyes(bench, wrong, Optics.paired(math.pi / 4, math.pi / 5), _poses(16))
    assert np.abs(g - s).mean() > 0.05
