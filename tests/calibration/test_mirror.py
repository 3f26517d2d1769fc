"""The mirror in the image: centre within 1 px and radii within 2 px across light and noise;
the radial→elevation map within 1° from the cone's geometry or from marker posts."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import sim.gantry as sg
from calibration.mirror import (
    cone_focal, detect_mirror, draw_detection, fit_azimuth, fit_elevation_map, marker_radii, mirror_calibration,
    post_sightings,
)
from rig.gantry.calibration import CalibrationError
from rig.scene import cylinder
from sim.gantry.camera import SimCamera
from sim.gantry.lighting import Lighting

from .conftest import post, target

LIGHT = {
    "uniform": None,
    "gradient+vignetting": Lighting(gradient=(0.6, 0.4), vignetting=0.5),
    "low light": Lighting(gain=0.2),
    "high noise": Lighting(noise_sd=15.0),
    "all at once": Lighting(gain=0.5, gradient=(-0.6, 0.5), vignetting=0.6, noise_sd=8.0),
}
VIEWS = {                       # what the mirror shows, and where the carriage stands (machine mm)
    "white target": (target(), (0.0, 0.0)),
    "room centre": (cylinder(), (300.0, 300.0)),
    "room near wall": (cylinder(), (400.0, 340.0)),   # part of the rim sees the black wall: little contrast with the housing
}


def _frame(bench, view: str, light: str, seed: int = 3) -> np.ndarray:
    scene, pos = VIEWS[view]
    bench.stage(scene)
    return SimCamera(bench, lighting=LIGHT[light], seed=seed).render(np.array(pos))


def _truth_elevation(g, rho):
    return 2 * g.half_angle - math.pi / 2 - np.arctan(np.asarray(rho) / g.focal_px)


@pytest.mark.parametrize("view", sorted(VIEWS))
@pytest.mark.parametrize("light", sorted(LIGHT))
def test_the_mirror_centre_is_found_within_a_pixel_and_the_radii_within_two(make_bench, view, light):
    b = make_bench()
    g = b.config.mirror
    det = detect_mirror(_frame(b, view, light))
    assert det.method == "hough"
    assert math.dist(det.centre, g.centre) < 1.0
    assert abs(det.inner_radius - g.inner_radius) < 2.0 and abs(det.outer_radius - g.outer_radius) < 2.0
    assert det.image_size == (g.width, g.height) and det.concentricity < 1.0


@pytest.mark.parametrize("light", ["gradient+vignetting", "all at once"])
def test_the_contour_method_alone_finds_it_as_well(make_bench, light):
    b = make_bench()
    g = b.config.mirror
    det = detect_mirror(_frame(b, "room centre", light), method="contour")
    assert det.method == "contour"
    assert math.dist(det.centre, g.centre) < 1.0 and abs(det.outer_radius - g.outer_radius) < 2.0


def test_when_hough_finds_no_circle_the_contours_stand_in_and_say_so(make_bench, monkeypatch):
    b = make_bench()
    frame = _frame(b, "white target", "gradient+vignetting")
    monkeypatch.setattr(cv2, "HoughCircles", lambda *a, **k: None)
    det = detect_mirror(frame)
    assert det.method == "contour" and math.dist(det.centre, b.config.mirror.centre) < 1.0


def test_averaging_frames_is_allowed_and_a_smaller_camera_scales(make_bench):
    b = make_bench(sg.BenchConfig(mirror=sg.MirrorGeometry().sized(320, 240)))
    g = b.config.mirror
    b.stage(target())
    cam = SimCamera(b, lighting=Lighting(noise_sd=20.0))
    frames = [cam.render(np.array([float(i), 0.0])) for i in range(4)]     # noise differs per position
    det = detect_mirror(frames)
    assert math.dist(det.centre, g.centre) < 1.0 and abs(det.outer_radius - g.outer_radius) < 2.0


@pytest.mark.parametrize("frame", [np.full((480, 640), 128, np.uint8), np.zeros((480, 640), np.uint8)])
def test_no_mirror_in_view_is_one_clear_error_naming_the_step(frame):
    with pytest.raises(CalibrationError, match=r"no mirror found.*rig calibrate mirror") as e:
        detect_mirror(frame)
    assert e.value.step == "mirror"


def test_the_cone_geometry_gives_elevations_within_a_degree(make_bench):
    b = make_bench()
    g = b.config.mirror
    det = detect_mirror(_frame(b, "white target", "all at once"))
    f = cone_focal(det.outer_radius, g.half_angle, camera_height_mm=g.camera_height_mm, rim_radius_mm=g.rim_radius_mm)
    cal = mirror_calibration(det, half_angle=g.half_angle, focal_px=f)
    rho = np.linspace(g.inner_radius, g.outer_radius, 50)
    err = np.degrees(np.abs(cal.elevation(rho) - _truth_elevation(g, rho)))
    assert err.max() < 1.0
    assert f == pytest.approx(g.focal_px, rel=0.01)
    with pytest.raises(CalibrationError, match="camera's height above the apex"):
        cone_focal(det.outer_radius, g.half_angle)


def _marker_run(bench, posts=((70.0, (1, 0)), (70.0, (0, 1)), (15.0, (1, 0)), (15.0, (0, 1)))):
    """View dark posts at machine (200, 200) from several distances along +x and +y: the sightings."""
    g = bench.config.mirror
    cam = SimCamera(bench)
    bench.stage(target())
    det = detect_mirror(cam.render(np.array([0.0, 0.0])))
    where = np.array([200.0, 200.0])
    sights, bearings, angles = [], [], []
    for height, direction in posts:
        bench.stage(target(objects=[post(where, height)]))
        for d in (90, 110, 140, 180, 230, 300, 380):
            pos = where + d * np.array(direction, float)
            ang, top, foot = marker_radii(cam.render(pos), det.centre, det.inner_radius, det.outer_radius)
            sights += post_sightings(top, foot, d, height_mm=height, radius_mm=10.0, eye_height_mm=30.0)
            bearings.append(math.atan2(*(where - pos)[::-1]))
            angles.append(ang)
    return g, det, sights, bearings, angles


@pytest.mark.parametrize("offset,flipped", [(0.0, False), (0.7, True)])
def test_marker_posts_of_two_heights_give_elevations_within_a_degree_and_the_azimuth(make_bench, offset, flipped):
    b = make_bench(sg.BenchConfig(mirror=sg.MirrorGeometry(azimuth_offset=offset, flipped=flipped)))
    g, det, sights, bearings, angles = _marker_run(b)
    r, h, d = zip(*sights)
    radii, elevations, rms = fit_elevation_map(r, h, d, det.inner_radius, det.outer_radius)
    err = np.degrees(np.abs(elevations - _truth_elevation(g, radii)))
    assert err.max() < 1.0 and rms < 0.5
    off, flip, arms = fit_azimuth(bearings, angles)
    assert flip == flipped and abs(math.remainder(off - offset, 2 * math.pi)) < math.radians(1.0)
    cal = mirror_calibration(det, radii=radii, elevations=elevations, azimuth_offset=off, flipped=flip)
    lo, hi = cal.band
    assert abs(math.degrees(lo) + 20.0) < 1.0 and abs(math.degrees(hi) - math.degrees(_truth_elevation(g, g.inner_radius))) < 1.0


def test_too_few_marker_sightings_are_refused():
    with pytest.raises(CalibrationError, match="seen only 2 times"):
        fit_elevation_map([50.0, 150.0], [70.0, 0.0], [100.0, 100.0], 8.0, 220.0)
    with pytest.raises(CalibrationError, match="20 degrees apart"):
        fit_azimuth([0.1, 0.1], [0.2, 0.2])


def test_the_drawing_shows_the_circles_on_the_frame(make_bench):
    b = make_bench()
    frame = _frame(b, "room centre", "uniform")
    det = detect_mirror(frame)
    g = b.config.mirror
    cal = mirror_calibration(det, half_angle=g.half_angle, focal_px=g.focal_px)
    img = draw_detection(frame, det, cal)
    assert img.shape == frame.shape + (3,) and img.dtype == np.uint8
    x = int(round(det.centre[0] + det.outer_radius))
    y = int(round(det.centre[1]))
    patch = img[y - 1: y + 2, x - 1: x + 2].reshape(-1, 3)
    assert np.any((patch[:, 1] > 200) & (patch[:, 2] < 100))        # the green rim circle is drawn there
