"""The built-in scene library: every scene loads by name and runs on SimRig, bodies outside
every object and wall throughout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics
from rig.scene import Scene, builtin_scenes, load_scene
from sim import SimParams, SimRig
from sim.reference import ref_clearance

R = SimParams().robot.radius
LIBRARY = ["box-room", "dark-mark", "obstacles", "two-objects", "striped-corridor", "doorway", "maze",
           "moving-object", "clutter"]


def clearance(scene: Scene, x: float, y: float, t: float) -> float:
    """Exact distance from (x, y) to the nearest solid object or room wall."""
    return ref_clearance(scene, x, y, t, walls=True)


def free_poses(scene: Scene, n: int, rng) -> np.ndarray:
    a = scene.arena
    hx, hy = (a.radius, a.radius) if a.shape == "circle" else (a.width / 2, a.depth / 2)
    out = []
    while len(out) < n:
        x, y = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
        if clearance(scene, x, y, 0.0) > R + 0.01:
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return np.array(out)


def test_the_library_holds_every_scene_by_name():
    assert set(LIBRARY) | {"cylinder"} <= set(builtin_scenes())


@pytest.mark.parametrize("name", LIBRARY)
def test_a_library_scene_runs_fifty_random_steps_with_bodies_outside_everything(name):
    scene = load_scene(name)
    assert scene.name == name
    rng = np.random.default_rng(sum(map(ord, name)))
    n = 24
    rig = SimRig(n)
    obs = rig.reset(scene, Optics.paired(math.pi / 2, math.pi / 5), free_poses(scene, n, rng), seed=1)
    eyes = [obs.eyes]
    for _ in range(50):
        obs = rig.step(rng.uniform(-1, 1, (n, 2)))
        eyes.append(obs.eyes)
        for x, y, _ in rig.poses():
            assert clearance(scene, x, y, rig.time) >= R - 1e-9
    e = np.array(eyes)
    assert np.all((e >= 0) & (e <= 1)) and e.std() > 0.01


def test_the_scenes_hold_what_their_names_promise():
    kinds = {n: [o.kind for o in load_scene(n).objects] for n in LIBRARY}
    assert load_scene("box-room").arena.shape == "rectangle" and kinds["box-room"] == []
    assert kinds["dark-mark"] == ["mark"] and load_scene("dark-mark").objects[0].brightness == 0.0
    assert kinds["two-objects"] == ["cylinder", "cylinder"]
    assert all(o.stripes > 0 for o in load_scene("striped-corridor").objects)
    assert kinds["doorway"].count("wall") == 2 and kinds["maze"].count("wall") >= 4
    assert any(o.moving for o in load_scene("moving-object").objects)
    assert len(kinds["clutter"]) >= 30 and {"cylinder", "box"} <= set(kinds["clutter"])
    assert {"cylinder", "box"} <= set(kinds["obstacles"])


def test_a_robot_passes_through_the_doorway_driving_straight_at_it():
    scene = load_scene("doorway")
    rig = SimRig(1, noise=False)
    rig.reset(scene, Optics.blind(), np.array([[-0.8, 0.0, 0.0]]))
    for _ in range(60):
        rig.step(np.ones((1, 2)))
    assert rig.poses()[0, 0] > 0.3 and rig.collision[0] == 0
