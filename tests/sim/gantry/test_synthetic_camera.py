"""The synthetic camera: the cylinder room as a conical mirror shows it."""

from __future__ import annotations

import math

import numpy as np

import sim.gantry as sg
from sim.gantry.camera import MirrorGeometry, SimCamera


def _camera(name="cam", **kw):
    return SimCamera(sg.new_bench(name, sg.BenchConfig(**kw)))


def _level_at(frame, g: MirrorGeometry, rho: float, azimuth: float) -> float:
    u = g.centre[0] + rho * math.cos(azimuth)
    v = g.centre[1] - rho * math.sin(azimuth)
    return float(frame[int(round(v)), int(round(u))])


def test_a_frame_is_640x480_gray_and_the_same_pose_gives_the_same_frame():
    cam = _camera()
    a, _, s1 = cam.grab()
    b, _, s2 = cam.grab()
    assert a.shape == (480, 640) and a.dtype == np.uint8 and np.array_equal(a, b) and s2 == s1 + 1


def test_from_the_room_centre_the_horizon_ring_shows_the_black_wall_and_the_rim_the_white_floor():
    cam = _camera()
    g = cam.geometry
    frame = cam.render(np.array([300.0, 300.0]))          # the arena's centre
    horizon = g.focal_px * math.tan(2 * g.half_angle - math.pi / 2)
    for az in np.linspace(0, 2 * math.pi, 12, endpoint=False):
        assert abs(_level_at(frame, g, horizon, az) - g.dark) < 8
        assert abs(_level_at(frame, g, g.outer_radius - 3, az) - g.bright) < 8
    assert abs(float(frame[int(g.centre[1]), int(g.centre[0])]) - g.apex_level) < 8
    assert abs(float(frame[5, 5]) - g.housing_level) < 8


def test_near_the_wall_the_wall_fills_more_of_the_image_on_its_side():
    cam = _camera()
    g = cam.geometry
    frame = cam.render(np.array([300.0 + 140.0, 300.0]))  # 0.78 world metres toward +x
    wall_side = _level_at(frame, g, 200, 0.0)             # looking down 17 degrees toward the near wall
    far_side = _level_at(frame, g, 200, math.pi)
    assert wall_side < g.dark + 10 and far_side > g.bright - 10


def test_the_image_azimuth_follows_the_calibrated_offset():
    cam = _camera("cam2", mirror=MirrorGeometry(azimuth_offset=math.pi / 2))
    g = cam.geometry
    frame = cam.render(np.array([440.0, 300.0]))
    assert _level_at(frame, g, 200, math.pi / 2) < g.dark + 10     # machine +x now appears at image "up"
