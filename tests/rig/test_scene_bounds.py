"""Scene files that parse but are nonsense, or hostile, are refused naming the file and the field."""

import pytest

from rig.scene import SceneError, builtin_scenes, load_scene

BASE = 'wall_height = 0.5\n[arena]\nshape = "circle"\nradius = 1.0\n'


def obj(**kw):
    body = "".join(f"{k} = {v}\n" for k, v in kw.items())
    return BASE + "[[objects]]\n" + body


NONSENSE = [
    (obj(kind='"cylinder"', x=50.0, y=0.0, radius=0.1), "outside the arena"),
    (obj(kind='"box"', x=0.0, y=-9.0, width=0.2, depth=0.2), "outside the arena"),
    (obj(kind='"wall"', x=0.0, y=0.0, x2=30.0, y2=0.0), "'x2, y2'"),
    (obj(kind='"mark"', x=3.0, y=3.0, radius=0.1), "outside the arena"),
    (obj(kind='"cylinder"', radius=1e308), "'radius'"),
    (obj(kind='"cylinder"', radius=0.1, height=40.0), "'height'"),
    (obj(kind='"cylinder"', radius=0.1, speed=1e9, path="[[0.0, 0.0], [0.5, 0.0]]"), "'speed'"),
    (obj(kind='"cylinder"', radius=0.1, speed=0.1, path="[[0.0, 0.0], [50.0, 0.0]]"), "path[1]"),
    (obj(kind='"cylinder"', radius=0.1, stripes=10**12), "'stripes'"),
    (obj(kind='"box"', width=0.1, depth=0.1, angle=1e300), "'angle'"),
    (obj(kind='"cylinder"', radius=10**400), "'radius'"),
    (BASE.replace("radius = 1.0", "radius = 1e9"), "'radius'"),
    ('wall_height = 1e12\n[arena]\nradius = 1.0\n', "'wall_height'"),
    ("wall_stripes = 99999999999\n" + BASE, "'wall_stripes'"),
]


@pytest.mark.parametrize("text, field", NONSENSE, ids=[f for _, f in NONSENSE])
def test_nonsense_scenes_are_refused_naming_the_field(tmp_path, text, field):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(SceneError) as e:
        load_scene(p)
    msg = str(e.value)
    assert str(p) in msg and field in msg and "\n" not in msg


@pytest.mark.parametrize("make, message", [
    (lambda p: p.mkdir(), "is a directory"),
    (lambda p: p.write_text("a = " + "[" * 3000 + "]" * 3000), "nested"),
    (lambda p: p.write_text("a = " + "{b = " * 3000 + "1" + "}" * 3000), "nested"),
    (lambda p: p.write_text("[" + ".".join(["a"] * 50000) + "]"), "nested"),
    (lambda p: p.write_bytes(b"x" * (2 << 20)), "more than"),
    (lambda p: p.write_bytes(b"\xff\xfe"), "UTF-8"),
])
def test_hostile_scene_files_are_refused_quickly(tmp_path, make, message):
    p = tmp_path / "s.toml"
    make(p)
    with pytest.raises(SceneError, match=message):
        load_scene(p)


def test_a_device_is_not_a_scene_file():
    with pytest.raises(SceneError, match="not a regular file"):
        load_scene("/dev/zero")


def test_every_builtin_scene_is_within_the_bounds():
    for name in builtin_scenes():
        load_scene(name)
