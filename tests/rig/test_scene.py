"""Scenes: the built-in room, TOML round trips, and bad files refused in one clear line."""

from __future__ import annotations

import pytest

from rig.scene import Arena, Scene, SceneError, SceneObject, builtin_scenes, cylinder, load_scene, scene_from_dict

GOOD = """
name = "test"
wall_height = 0.5

[arena]
shape = "circle"
radius = 1.0

[brightness]
wall = 0.0
floor = 1.0
ceiling = 1.0
"""


def write(tmp_path, text: str, name: str = "scene.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_the_builtin_cylinder_is_the_papers_room():
    s = cylinder()
    assert "cylinder" in builtin_scenes()
    assert s.arena.shape == "circle" and s.arena.radius == 1.0 and s.wall_height == 0.5
    assert (s.wall_brightness, s.floor_brightness, s.ceiling_brightness) == (0.0, 1.0, 1.0)
    assert s.objects == ()


def test_a_good_file_loads(tmp_path):
    s = load_scene(write(tmp_path, GOOD))
    assert s == Scene("test", Arena("circle", 1.0), 0.5, 0.0, 1.0, 1.0)


def test_a_scene_with_objects_and_stripes_round_trips_through_its_table():
    s = Scene("busy", Arena("rectangle", width=2.0, depth=1.5), 0.6, 0.1, 0.9, 0.8, 4, 0.5,
              (SceneObject("cylinder", 0.3, -0.2, radius=0.05, height=0.3, brightness=0.2),
               SceneObject("box", -0.4, 0.1, width=0.2, depth=0.1, angle=0.5, height=0.2, path=((0, 0), (0.1, 0.2)), speed=0.05)))
    assert scene_from_dict(s.to_dict(), "x.toml") == s


def test_scaled_scene_multiplies_every_length():
    s = cylinder().scaled(0.25)
    assert s.arena.radius == 0.25 and s.wall_height == 0.125
    assert s.floor_brightness == 1.0


@pytest.mark.parametrize(
    "text,problem",
    [
        ('name = "x"\n[arena]\nradius = 1.0\n', "missing required field 'wall_height'"),
        ('name = "x"\nwall_height = 0.5\n', "missing required field 'arena'"),
        (GOOD.replace("wall_height = 0.5", 'wall_height = "tall"'), "'wall_height' must be a number"),
        (GOOD.replace("radius = 1.0", "radius = true"), "'radius' must be a number"),
        (GOOD.replace("radius = 1.0", "radius = -1.0"), "radius must be positive"),
        (GOOD.replace("wall_height = 0.5", "wall_height = -0.5"), "wall_height must be positive"),
        (GOOD.replace('shape = "circle"', 'shape = "hexagon"'), "shape must be 'circle' or 'rectangle'"),
        (GOOD.replace('shape = "circle"\nradius = 1.0', 'shape = "rectangle"\nwidth = 1.0'), "needs 'width' and 'depth'"),
        (GOOD.replace('shape = "circle"\nradius = 1.0', 'shape = "rectangle"\nwidth = 1.0\ndepth = 0.0'), "positive width and depth"),
        (GOOD.replace("wall = 0.0", "wall = 1.5"), "must be in [0, 1]"),
        (GOOD + "colour = 3\n", "unknown field(s) colour"),
        (GOOD.replace("radius = 1.0", "radius = 1.0\nradius_m = 2.0"), "unknown field(s) radius_m"),
        (GOOD.replace("floor = 1.0", "floor = 1.0\nsky = 0.5"), "unknown field(s) sky"),
        (GOOD.replace("wall_height = 0.5", "wall_height = 0.5\nwall_stripes = 2.5"), "'wall_stripes' must be a whole number"),
        (GOOD + "\n[[objects]]\nx = 0.1\n", "missing required field 'kind'"),
        (GOOD + '\n[[objects]]\nkind = "pyramid"\n', "object kind must be one of"),
        (GOOD + '\n[[objects]]\nkind = "cylinder"\nradius = -0.1\n', "needs a positive radius"),
        (GOOD + '\n[[objects]]\nkind = "cylinder"\nradius = 0.1\nglow = 1\n', "unknown field(s) glow"),
        (GOOD + '\n[[objects]]\nkind = "box"\nwidth = 0.1\ndepth = 0.1\npath = [1, 2]\n', "'path' must be a list of [x, y] pairs"),
        ('name = "x"\nwall_height = 0.5\narena = 3\n', "'arena' must be a table"),
        (GOOD.replace("radius = 1.0", "radius = nan"), "must be finite"),
    ],
)
def test_bad_scene_files_fail_naming_the_file_and_the_problem(tmp_path, text, problem):
    p = write(tmp_path, text, "bad-scene.toml")
    with pytest.raises(SceneError) as e:
        load_scene(p)
    msg = str(e.value)
    assert str(p) in msg
    assert problem in msg
    assert "\n" not in msg


def test_a_file_that_is_not_toml_fails_naming_the_file(tmp_path):
    p = write(tmp_path, "name = \n[arena\n", "broken.toml")
    with pytest.raises(SceneError, match="broken.toml: not valid TOML"):
        load_scene(p)


def test_a_missing_file_or_unknown_builtin_fails_listing_the_builtins(tmp_path):
    with pytest.raises(SceneError, match="no such scene file or built-in scene.*cylinder"):
        load_scene(tmp_path / "absent.toml")
    with pytest.raises(SceneError, match="nowhere"):
        load_scene("nowhere")


def test_scene_error_is_a_value_error():
    assert issubclass(SceneError, ValueError)
