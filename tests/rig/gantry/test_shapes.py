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


def test_tilted_receptors_read_the_panorama_rows_the_sim_casts(make_bench, open_rig):
    # the gantry's virtual receptors placed above and below the horizon (genotype format 3)
    # see the triangle and the square as the sim's tilted rays do; level ones would not
    scene = load_scene("triangle-square")
    tilted = Optics(math.pi / 16, (0.0, 0.0, 0.1), elevations=(-0.15, 0.1, -0.05))
    level = Optics(math.pi / 16, (0.0, 0.0, 0.1))
    gantry = open_rig(make_bench(sg.BenchConfig()), params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    poses = [np.array([x, y, h]) for x, y, h in
             [(0.3, 0.0, 0.0), (0.5, 0.05, 0.05), (-0.45, 0.0, math.pi), (-0.3, -0.05, math.pi - 0.05)]]
    g = np.array([gantry.reset(scene, tilted, p[None]).eyes[0] for p in poses])
    s = np.array([sim.reset(scene, tilted, p[None]).eyes[0] for p in poses])
    f = np.array([sim.reset(scene, level, p[None]).eyes[0] for p in poses])
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.25, (g, s)
    assert np.abs(s - f).mean() > 0.1                      # the tilt is what the two agree about
