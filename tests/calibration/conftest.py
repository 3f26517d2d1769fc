"""Benches with known truth for the calibration tests, and the targets a user would lay out."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import sim.gantry as sg
from rig.commands.mock_gantry import enable_simulated_gantry
from rig.gantry.calibration import ArenaCalibration
from rig.scene import Arena, Scene, SceneObject

_names = itertools.count()
ARENA = ArenaCalibration()          # the benches' own world → machine map (origin 300, 300; 180 mm per m)


@pytest.fixture
def make_bench():
    made = []

    def make(config: sg.BenchConfig | None = None) -> sg.Bench:
        enable_simulated_gantry()
        name = f"cal{next(_names)}"
        made.append(name)
        return sg.new_bench(name, config or sg.BenchConfig())

    yield make
    for n in made:
        sg.drop_bench(n)


def world(xy_mm) -> tuple[float, float]:
    w = ARENA.to_world(np.asarray(xy_mm, float))
    return float(w[0]), float(w[1])


def target(brightness: float = 1.0, objects=()) -> Scene:
    """A uniform room covering the whole travel (white or black card round the mirror), with objects."""
    return Scene(name="target", arena=Arena("rectangle", width=3.6, depth=3.6), wall_height=1.2, wall_brightness=brightness,
                 floor_brightness=brightness, ceiling_brightness=brightness, objects=tuple(objects))


def post(xy_mm, height_mm: float, radius_mm: float = 10.0) -> SceneObject:
    x, y = world(xy_mm)
    return SceneObject("cylinder", x=x, y=y, radius=radius_mm / ARENA.scale, height=height_mm / ARENA.scale, brightness=0.0)


def mark(xy_mm, radius_mm: float = 6.0) -> SceneObject:
    x, y = world(xy_mm)
    return SceneObject("mark", x=x, y=y, radius=radius_mm / ARENA.scale, brightness=0.0)
