"""Shapes drawn on walls in scene files: read, written back, and refused when malformed."""

import pytest

from rig.scene import SceneError, load_scene, scene_from_dict

BASE = {"name": "s", "wall_height": 0.5, "arena": {"shape": "rectangle", "width": 2.0, "depth": 1.5}}
TRI = {"kind": "triangle", "x": 1.0, "y": 0.0, "facing": 3.14159, "width": 0.3, "height": 0.3, "z": 0.15}


def test_a_scenes_shapes_round_trip_through_its_table_and_scale_with_it():
    scene = load_scene("triangle-square")
    assert [s.kind for s in scene.shapes] == ["triangle", "rectangle"]
    assert scene_from_dict(scene.to_dict()) == scene
    big = scene.scaled(2.0)
    assert big.shapes[0].width == 2 * scene.shapes[0].width and big.shapes[0].facing == scene.shapes[0].facing


@pytest.mark.parametrize("bad, message", [
    ({**TRI, "kind": "circle"}, "shape kind"),
    ({k: v for k, v in TRI.items() if k != "z"}, "missing required field"),
    ({**TRI, "width": -0.1}, "positive width"),
    ({**TRI, "brightness": 2.0}, r"\[0, 1\]"),
    ({**TRI, "colour": "red"}, "unknown field"),
    ({**TRI, "x": "one"}, "must be a number"),
])
def test_a_malformed_shape_is_refused_with_the_file_and_the_problem(bad, message):
    with pytest.raises(SceneError, match=message) as e:
        scene_from_dict({**BASE, "shapes": [bad]}, "room.toml")
    assert "room.toml shapes[0]" in str(e.value)
