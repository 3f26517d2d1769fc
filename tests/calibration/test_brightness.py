"""Dark and bright levels from black and white targets, or from the scene, against the bench's truth."""

from __future__ import annotations

import numpy as np
import pytest

import sim.gantry as sg
from calibration.brightness import from_scene, from_targets
from rig.gantry.calibration import CalibrationError, calibration_from_table
from rig.scene import cylinder
from sim.gantry.camera import SimCamera
from sim.gantry.lighting import Lighting

from .conftest import target


def _shots(bench, scene, pos=(300.0, 300.0), n=4, lighting=None):
    bench.stage(scene)
    cam = SimCamera(bench, lighting=lighting)
    return [cam.render(np.array(pos) + (0.3 * i, 0.0)) for i in range(n)]


def test_black_and_white_targets_give_the_levels_the_camera_maps_0_and_1_to(make_bench):
    b = make_bench(sg.BenchConfig(mirror=sg.MirrorGeometry(dark=35.0, bright=205.0, noise_sd=4.0)))
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    res = from_targets(_shots(b, target(0.0)), _shots(b, target(1.0)), mirror)
    assert res.calibration.dark == pytest.approx(35.0, abs=1.0) and res.calibration.bright == pytest.approx(205.0, abs=1.0)
    assert not res.warnings


def test_the_scene_itself_gives_them_from_its_black_walls_and_white_floor(make_bench):
    b = make_bench()
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    res = from_scene(_shots(b, cylinder()), mirror)
    assert res.calibration.dark == pytest.approx(20.0, abs=3.0) and res.calibration.bright == pytest.approx(230.0, abs=3.0)


def test_uneven_light_is_reported(make_bench):
    b = make_bench()
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    light = Lighting(gain=0.8, gradient=(0.3, 0.0), vignetting=0.4)
    res = from_targets(_shots(b, target(0.0), lighting=light), _shots(b, target(1.0), lighting=light), mirror)
    assert any("bright level varies" in w for w in res.warnings)


@pytest.mark.parametrize("light,match", [(Lighting(gain=0.08), "only .* levels apart"),
                                         (Lighting(gain=1.4), "saturates")])
def test_too_little_range_or_a_saturated_white_is_refused(make_bench, light, match):
    b = make_bench()
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    with pytest.raises(CalibrationError, match=match + r".*rig calibrate brightness"):
        from_targets(_shots(b, target(0.0), lighting=light), _shots(b, target(1.0), lighting=light), mirror)


def test_frames_of_another_size_than_the_mirror_calibration_are_stale(make_bench):
    b = make_bench()
    mirror = calibration_from_table(sg.bench_calibration_table(b.name)).mirror
    small = [np.zeros((240, 320), np.uint8)]
    with pytest.raises(CalibrationError, match="320x240.*rig calibrate mirror"):
        from_targets(small, small, mirror)
