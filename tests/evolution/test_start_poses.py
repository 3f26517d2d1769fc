"""Random starts stand clear of every solid object, whatever the route (`--scene` or `--task`)."""

import numpy as np
import pytest

from evolution.arena import StartPoseError, check_start_room, solid_clearance
from evolution.episode import START_MARGIN, start_pose
from rig.interface import RobotParams
from rig.scene import Arena, Scene, SceneObject, builtin_scenes, load_scene
from inprocess import rig  # noqa: E402  (tests/inprocess.py)

ROBOT = RobotParams()
SOLID_SCENES = [n for n in builtin_scenes() if any(o.kind != "mark" for o in load_scene(n).objects)]


def test_the_six_builtin_scenes_with_solid_objects_are_the_ones_the_issue_names():
    assert set(SOLID_SCENES) >= {"clutter", "obstacles", "two-objects", "maze", "doorway", "moving-object"}


@pytest.mark.parametrize("name", SOLID_SCENES)
def test_bare_scene_start_poses_keep_the_body_clear_of_every_object(name):
    scene = load_scene(name)
    poses = np.stack([start_pose(s, scene, ROBOT) for s in range(300)])
    clear = solid_clearance(scene, poses[:, 0], poses[:, 1])
    assert clear.min() >= ROBOT.radius + START_MARGIN
    assert np.array_equal(poses[7], start_pose(7, scene, ROBOT))  # a trial starts where it always starts


def test_object_free_scenes_keep_their_old_starts_bit_for_bit():
    # the paper's room: the disc sampler, unchanged (resume and reproduce guarantees rest on it)
    rng = np.random.default_rng(np.random.SeedSequence([5, 0]))
    r = (1.0 - ROBOT.radius - START_MARGIN) * np.sqrt(rng.random())
    phi = rng.uniform(-np.pi, np.pi)
    assert np.array_equal(start_pose(5, load_scene("cylinder"), ROBOT)[:2], [r * np.cos(phi), r * np.sin(phi)])


@pytest.mark.parametrize("name", ["clutter", "maze"])
def test_evolve_and_run_with_a_bare_solid_scene_finish(tmp_path, name):
    code, out, err = rig("evolve", "--scene", name, "--population", "4", "--trials", "2", "--steps", "5",
                         "--generations", "1", "--out", tmp_path / "run", "--quiet")
    assert code == 0, err
    code, out, err = rig("run", tmp_path / "run" / "best.json", "--scene", name, "--trials", "3", "--steps", "5")
    assert code == 0, err
    assert "worst" in out


def test_a_rectangle_too_small_for_the_robot_is_refused_in_one_line_before_a_run_starts(tmp_path):
    (tmp_path / "tiny.toml").write_text('wall_height = 0.5\n[arena]\nshape = "rectangle"\nwidth = 0.15\ndepth = 3.0\n')
    code, out, err = rig("evolve", "--scene", tmp_path / "tiny.toml", "--generations", "1", "--out", tmp_path / "run")
    assert code == 1
    assert len(err.strip().splitlines()) == 1 and "no room for a robot" in err
    assert not (tmp_path / "run").exists()


def test_a_floor_with_no_free_spot_is_refused_with_its_own_error():
    full = Scene("full", Arena("circle", 1.0), objects=(SceneObject("cylinder", radius=0.95),))
    with pytest.raises(StartPoseError, match="no free start pose"):
        check_start_room(full, ROBOT.radius)
