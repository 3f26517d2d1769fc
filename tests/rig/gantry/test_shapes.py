"""Shapes drawn on walls (the gantry papers' triangle and square) are seen by the simulated
gantry's camera as the sim's ray caster sees them."""

from __future__ import annotations

import math

import numpy as np

import sim.gantry as sg
from rig.interface import Optics, RobotParams
from rig.scene import load_scene
from sim.rig import SimRig


def test_the_simulated_cameras_receptors_see_the_triangle_and_the_square_as_the_sim_does(make_bench, open_rig):
    scene = load_scene("triangle-square")
    bare = load_scene("triangle-square").__class__(**{**scene.__dict__, "shapes": ()})
    optics = Optics(math.pi / 8, (0.15, 0.0, -0.15))
    gantry = open_rig(make_bench(sg.BenchConfig()), params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    poses = [np.array([x, y, h]) for x, y, h in
             [(0.3, 0.0, 0.0), (0.5, 0.1, 0.05), (-0.45, 0.0, math.pi), (-0.5, -0.1, math.pi - 0.05), (0.0, 0.2, -0.2)]]
    g = np.array([gantry.reset(scene, optics, p[None]).eyes[0] for p in poses])
    s = np.array([sim.reset(scene, optics, p[None]).eyes[0] for p in poses])
    b = np.array([sim.reset(bare, optics, p[None]).eyes[0] for p in poses])
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.25, (g, s)
    assert np.abs(s - b).mean() > 0.1                      # the shapes are in view: the agreement is about them


POSES = [np.array(p) for p in [(0.3, 0.0, 0.0), (0.5, 0.05, 0.3), (-0.45, 0.0, math.pi), (-0.3, -0.05, math.pi - 0.3)]]


def _gantry_sim_and_other(make_bench, open_rig, optics, other):
    """Receptor values at POSES in the triangle-square room: the simulated gantry's and the
    sim's for ``optics``, and the sim's for ``other`` (the same eyes without what is tested)."""
    scene = load_scene("triangle-square")
    gantry = open_rig(make_bench(sg.BenchConfig()), params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    g = np.array([gantry.reset(scene, optics, p[None]).eyes[0] for p in POSES])
    s = np.array([sim.reset(scene, optics, p[None]).eyes[0] for p in POSES])
    o = np.array([sim.reset(scene, other, p[None]).eyes[0] for p in POSES])
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.25, (g, s)
    return s, o


def test_tilted_receptors_read_the_panorama_rows_the_sim_casts(make_bench, open_rig):
    # the gantry's virtual receptors placed above and below the horizon (genotype format 3)
    # see the triangle and the square as the sim's tilted rays do
    s, level = _gantry_sim_and_other(make_bench, open_rig,
                                     Optics(math.pi / 16, (0.0, 0.0, 0.1), elevations=(-0.15, 0.1, -0.05)),
                                     Optics(math.pi / 16, (0.0, 0.0, 0.1)))
    assert np.abs(s - level).mean() > 0.05                 # the tilt is what the two agree about


def test_receptors_of_their_own_widths_read_the_panorama_as_the_sim_casts_them(make_bench, open_rig):
    s, shared = _gantry_sim_and_other(
        make_bench, open_rig,
        Optics(math.pi / 16, (0.0, 0.3, -0.3), elevations=(-0.1, 0.05, 0.0),
               acceptances=(math.pi / 16, math.pi / 4, math.pi / 8)),
        Optics(math.pi / 4, (0.0, 0.3, -0.3), elevations=(-0.1, 0.05, 0.0)))
    assert np.abs(s - shared).mean() > 0.05                # the widths are what the two agree about
