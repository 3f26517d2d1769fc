"""The unwarp and the virtual photoreceptors: agreement with the sim backend in the cylinder room."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sim.gantry as sg
from rig.gantry.calibration import calibration_from_table
from rig.gantry.mirror import Retina, Unwarper
from rig.interface import Optics, RobotParams
from rig.scene import cylinder
from sim.rig import SimRig


def _poses(n, seed=1, reach=0.8):
    rng = np.random.default_rng(seed)
    r = reach * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, n)], axis=1)


def _eyes_on_both(make_bench, open_rig, optics, poses, calibration=None):
    b = make_bench(sg.BenchConfig())
    gantry = open_rig(b, calibration, params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    g, s = [], []
    for p in poses:
        g.append(gantry.reset(cylinder(), optics, p[None]).eyes[0])
        s.append(sim.reset(cylinder(), optics, p[None]).eyes[0])
    return np.array(g), np.array(s)


@pytest.mark.parametrize("acceptance", [math.pi / 4, math.pi / 3])
def test_gantry_receptors_agree_with_the_sim_in_the_cylinder_room(make_bench, open_rig, acceptance):
    # the paper's room scaled to the rig (180 mm per metre); rays within the mirror's band
    g, s = _eyes_on_both(make_bench, open_rig, Optics.paired(acceptance, math.pi / 5), _poses(16))
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.2
    assert s.std() > 0.1                     # the poses see different things: the agreement is not trivial


def test_a_calibration_with_the_centre_off_by_20_pixels_disagrees(make_bench, open_rig):
    t = sg.bench_calibration_table("offcentre")
    t["mirror"]["centre"] = [t["mirror"]["centre"][0] + 20.0, t["mirror"]["centre"][1]]
    optics = Optics.paired(math.pi / 4, math.pi / 5)
    g, s = _eyes_on_both(make_bench, open_rig, optics, _poses(16), calibration_from_table(t))
    assert np.abs(g - s).mean() > 0.05


def test_rotation_is_done_in_software():
    # a panorama dark in one azimuth sector: a receptor sees it only when the heading points it there
    cal = calibration_from_table(sg.bench_calibration_table("rot"))
    un = Unwarper(cal.mirror)
    pano = np.full((un.height, un.width), cal.brightness.bright, dtype=np.float32)
    pano[:, 80:100] = cal.brightness.dark                   # azimuth 80..100 degrees
    eye = Retina(un, cal.brightness, math.radians(10), np.array([0.0]), 4)
    assert eye.brightness(pano, math.radians(90))[0] == pytest.approx(0.0, abs=1e-6)
    assert eye.brightness(pano, math.radians(0))[0] == pytest.approx(1.0, abs=1e-6)


def test_the_unwarp_puts_each_elevation_on_its_radius():
    cal = calibration_from_table(sg.bench_calibration_table("rings"))
    m = cal.mirror
    un = Unwarper(m, 360, 90)
    h, w = m.image_size[1], m.image_size[0]
    v, u = np.mgrid[0:h, 0:w]
    rho = np.hypot(u - m.centre[0], v - m.centre[1])
    frame = rho.astype(np.float32)                           # each pixel's level is its radius
    pano = un.unwarp(frame)
    want = m.radius(un.elevations)[:, None]
    assert np.abs(pano - want).max() < 0.3
