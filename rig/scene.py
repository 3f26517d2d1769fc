"""The scene model: an arena, its brightnesses, and the objects in it, loaded from TOML.

A scene file looks like this (all lengths in metres, brightness in [0, 1])::

    name = "cylinder"
    wall_height = 0.5

    [arena]
    shape = "circle"        # or "rectangle" with width = ..., depth = ...
    radius = 1.0

    [brightness]
    wall = 0.0
    floor = 1.0
    ceiling = 1.0

    [[objects]]             # optional, any number
    kind = "cylinder"       # cylinder | box | wall | mark
    x = 0.3
    y = -0.2
    radius = 0.05           # cylinder, mark (a dark disc on the floor)
    # width, depth, angle   # box (angle in radians); wall: x2, y2, thickness
    height = 0.3
    brightness = 0.2
    stripes = 0             # vertical stripes round/along the object; 0 = plain
    stripe_brightness = 1.0
    path = [[0.3, -0.2], [0.3, 0.4]]   # moving object: waypoints, looped
    speed = 0.05

The room is closed: a circular arena has a flat ceiling at ``wall_height``. Unknown
keys, wrong types and impossible sizes are refused with a ``SceneError`` naming the
file and the problem. The paper's room (§3.2.1) is the built-in scene ``cylinder``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rig import safeio


class SceneError(ValueError):
    """A scene file or table that cannot be used; the message names the file."""


OBJECT_KINDS = ("cylinder", "box", "wall", "mark")


@dataclass(frozen=True)
class Arena:
    shape: str = "circle"
    radius: float = 1.0
    width: float = 0.0
    depth: float = 0.0

    def __post_init__(self) -> None:
        if self.shape == "circle":
            if not self.radius > 0:
                raise ValueError(f"arena radius must be positive, got {self.radius}")
        elif self.shape == "rectangle":
            if not (self.width > 0 and self.depth > 0):
                raise ValueError(f"rectangle arena needs positive width and depth, got {self.width} x {self.depth}")
        else:
            raise ValueError(f"arena shape must be 'circle' or 'rectangle', got {self.shape!r}")

    @property
    def half_extent(self) -> float:
        """Radius of the smallest centred circle holding the arena."""
        if self.shape == "circle":
            return self.radius
        return math.hypot(self.width, self.depth) / 2

    def inscribed(self) -> float:
        """Radius of the largest centred circle inside the arena."""
        return self.radius if self.shape == "circle" else min(self.width, self.depth) / 2


@dataclass(frozen=True)
class SceneObject:
    kind: str
    x: float = 0.0
    y: float = 0.0
    radius: float = 0.0
    width: float = 0.0
    depth: float = 0.0
    angle: float = 0.0
    x2: float = 0.0
    y2: float = 0.0
    thickness: float = 0.02
    height: float = 0.0
    brightness: float = 0.0
    stripes: int = 0
    stripe_brightness: float = 1.0
    path: tuple[tuple[float, float], ...] = ()
    speed: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in OBJECT_KINDS:
            raise ValueError(f"object kind must be one of {', '.join(OBJECT_KINDS)}, got {self.kind!r}")
        if self.kind in ("cylinder", "mark") and not self.radius > 0:
            raise ValueError(f"a {self.kind} needs a positive radius, got {self.radius}")
        if self.kind == "box" and not (self.width > 0 and self.depth > 0):
            raise ValueError(f"a box needs positive width and depth, got {self.width} x {self.depth}")
        if self.kind == "wall":
            if math.hypot(self.x2 - self.x, self.y2 - self.y) <= 0:
                raise ValueError("a wall needs two distinct ends (x, y) and (x2, y2)")
            if not self.thickness > 0:
                raise ValueError(f"a wall needs a positive thickness, got {self.thickness}")
        if self.height < 0:
            raise ValueError(f"object height must be >= 0, got {self.height}")
        _check_unit("object brightness", self.brightness)
        _check_unit("object stripe_brightness", self.stripe_brightness)
        if self.stripes < 0:
            raise ValueError(f"stripes must be >= 0, got {self.stripes}")
        if self.speed < 0:
            raise ValueError(f"speed must be >= 0, got {self.speed}")
        object.__setattr__(self, "path", tuple((float(p[0]), float(p[1])) for p in self.path))
        if self.path and len(self.path) < 2:
            raise ValueError("a path needs at least two waypoints")

    @property
    def moving(self) -> bool:
        return bool(self.path) and self.speed > 0

    def position_at(self, t: float) -> tuple[float, float]:
        """Where the object's (x, y) is at scene time ``t`` (s).

        A moving object starts at its first waypoint and travels the closed polyline
        of its path (last waypoint back to the first) at ``speed``, looping; a wall
        keeps its shape, (x2, y2) moving with (x, y). A still object stays at (x, y).
        """
        if not self.moving:
            return (self.x, self.y)
        pts = self.path + (self.path[0],)
        lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:])]
        loop = sum(lengths)
        if loop <= 0:
            return self.path[0]
        s = (self.speed * t) % loop
        for (ax, ay), (bx, by), seg in zip(pts, pts[1:], lengths):
            if s <= seg and seg > 0:
                u = s / seg
                return (ax + u * (bx - ax), ay + u * (by - ay))
            s -= seg
        return self.path[0]


SHAPE_KINDS = ("rectangle", "triangle")


@dataclass(frozen=True)
class Shape:
    """A flat shape drawn on a wall or an object's side (the gantry papers' white card,
    triangle and square): centred at (x, y) on that surface and ``z`` m above the floor,
    facing ``facing`` (radians, the direction its drawn side looks towards), ``width``
    wide at its base and ``height`` tall; a triangle points up. A ray that meets a
    vertical surface within 5 mm of the shape's plane, inside its outline, sees
    ``brightness``; later shapes are drawn over earlier ones."""

    kind: str
    x: float
    y: float
    facing: float
    width: float
    height: float
    z: float
    brightness: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in SHAPE_KINDS:
            raise ValueError(f"shape kind must be one of {', '.join(SHAPE_KINDS)}, got {self.kind!r}")
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"a shape needs positive width and height, got {self.width} x {self.height}")
        _check_unit("shape brightness", self.brightness)


@dataclass(frozen=True)
class Scene:
    """An arena with a wall height, brightness of walls, floor and ceiling, and objects."""

    name: str = "cylinder"
    arena: Arena = field(default_factory=Arena)
    wall_height: float = 0.5
    wall_brightness: float = 0.0
    floor_brightness: float = 1.0
    ceiling_brightness: float = 1.0
    wall_stripes: int = 0
    wall_stripe_brightness: float = 1.0
    objects: tuple[SceneObject, ...] = ()
    shapes: tuple[Shape, ...] = ()

    def __post_init__(self) -> None:
        if not self.wall_height > 0:
            raise ValueError(f"wall_height must be positive, got {self.wall_height}")
        for n in ("wall_brightness", "floor_brightness", "ceiling_brightness", "wall_stripe_brightness"):
            _check_unit(n, getattr(self, n))
        if self.wall_stripes < 0:
            raise ValueError(f"wall_stripes must be >= 0, got {self.wall_stripes}")
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "shapes", tuple(self.shapes))

    def scaled(self, factor: float) -> "Scene":
        """The same scene with every length multiplied by ``factor`` (e.g. to fit a rig)."""
        if not factor > 0:
            raise ValueError("scale factor must be positive")
        a = self.arena
        arena = Arena(a.shape, a.radius * factor, a.width * factor, a.depth * factor)
        objs = tuple(
            SceneObject(
                **{
                    **o.__dict__,
                    **{k: getattr(o, k) * factor for k in ("x", "y", "radius", "width", "depth", "x2", "y2", "thickness", "height", "speed")},
                    "path": tuple((px * factor, py * factor) for px, py in o.path),
                }
            )
            for o in self.objects
        )
        shapes = tuple(Shape(sh.kind, sh.x * factor, sh.y * factor, sh.facing, sh.width * factor, sh.height * factor,
                             sh.z * factor, sh.brightness) for sh in self.shapes)
        return Scene(self.name, arena, self.wall_height * factor, self.wall_brightness, self.floor_brightness,
                     self.ceiling_brightness, self.wall_stripes, self.wall_stripe_brightness, objs, shapes)

    def to_dict(self) -> dict[str, Any]:
        """A TOML-ready table that ``scene_from_dict`` reads back to an equal scene."""
        a = self.arena
        arena: dict[str, Any] = {"shape": a.shape}
        if a.shape == "circle":
            arena["radius"] = a.radius
        else:
            arena.update(width=a.width, depth=a.depth)
        d: dict[str, Any] = {
            "name": self.name,
            "wall_height": self.wall_height,
            "arena": arena,
            "brightness": {"wall": self.wall_brightness, "floor": self.floor_brightness, "ceiling": self.ceiling_brightness},
        }
        if self.wall_stripes:
            d["wall_stripes"] = self.wall_stripes
            d["wall_stripe_brightness"] = self.wall_stripe_brightness
        if self.objects:
            defaults = SceneObject("cylinder", radius=1.0).__dict__
            d["objects"] = [
                {k: ([list(p) for p in v] if k == "path" else v) for k, v in o.__dict__.items() if k == "kind" or v != defaults[k]}
                for o in self.objects
            ]
        if self.shapes:
            d["shapes"] = [dict(sh.__dict__) for sh in self.shapes]
        return d


def _check_unit(name: str, v: float) -> None:
    if not (0.0 <= v <= 1.0):
        raise ValueError(f"{name} must be in [0, 1], got {v}")


_TOP_KEYS = {"name", "wall_height", "arena", "brightness", "wall_stripes", "wall_stripe_brightness", "objects", "shapes"}
_ARENA_KEYS = {"shape", "radius", "width", "depth"}
_BRIGHT_KEYS = {"wall", "floor", "ceiling"}
_NUM_FIELDS = {"x", "y", "radius", "width", "depth", "angle", "x2", "y2", "thickness", "height", "brightness",
               "stripe_brightness", "speed"}


def _num(where: str, key: str, v: Any) -> float:
    return safeio.number(v, f"{where}: '{key}'", error=SceneError)


def _int(where: str, key: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise SceneError(f"{where}: '{key}' must be a whole number, got {safeio._short(v)}")
    if not 0 <= v <= MAX_STRIPES:
        raise SceneError(f"{where}: '{key}' must be in [0, {MAX_STRIPES}], got {safeio._short(v)}")
    return v


def _table(where: str, key: str, v: Any) -> dict:
    if not isinstance(v, dict):
        raise SceneError(f"{where}: '{key}' must be a table, got {type(v).__name__}")
    return v


def _unknown(where: str, got: dict, allowed: set[str]) -> None:
    extra = sorted(set(got) - allowed)
    if extra:
        raise SceneError(f"{where}: unknown field(s) {', '.join(extra)} (allowed: {', '.join(sorted(allowed))})")


def scene_from_dict(d: dict, source: str = "<scene>") -> Scene:
    """Build and validate a scene from a parsed TOML table; errors name ``source``."""
    _table(source, "scene", d)
    _unknown(source, d, _TOP_KEYS)
    for key in ("arena", "wall_height"):
        if key not in d:
            raise SceneError(f"{source}: missing required field '{key}'")
    name = d.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise SceneError(f"{source}: 'name' must be a string")
    arena_d = _table(source, "arena", d["arena"])
    _unknown(f"{source} [arena]", arena_d, _ARENA_KEYS)
    shape = arena_d.get("shape", "circle")
    if not isinstance(shape, str):
        raise SceneError(f"{source} [arena]: 'shape' must be a string")
    kw = {k: _num(f"{source} [arena]", k, arena_d[k]) for k in ("radius", "width", "depth") if k in arena_d}
    if shape == "circle" and "radius" not in kw:
        raise SceneError(f"{source} [arena]: a circle arena needs 'radius'")
    if shape == "rectangle" and not {"width", "depth"} <= set(kw):
        raise SceneError(f"{source} [arena]: a rectangle arena needs 'width' and 'depth'")
    bright = _table(source, "brightness", d.get("brightness", {}))
    _unknown(f"{source} [brightness]", bright, _BRIGHT_KEYS)
    objects = []
    raw_objs = d.get("objects", [])
    if not isinstance(raw_objs, list):
        raise SceneError(f"{source}: 'objects' must be an array of tables ([[objects]])")
    for i, od in enumerate(raw_objs):
        where = f"{source} objects[{i}]"
        od = _table(source, f"objects[{i}]", od)
        _unknown(where, od, _NUM_FIELDS | {"kind", "stripes", "path"})
        if "kind" not in od:
            raise SceneError(f"{where}: missing required field 'kind'")
        okw: dict[str, Any] = {k: _num(where, k, v) for k, v in od.items() if k in _NUM_FIELDS}
        if "stripes" in od:
            okw["stripes"] = _int(where, "stripes", od["stripes"])
        if "path" in od:
            p = od["path"]
            if not isinstance(p, list) or not all(isinstance(q, list) and len(q) == 2 for q in p):
                raise SceneError(f"{where}: 'path' must be a list of [x, y] pairs")
            okw["path"] = tuple((_num(where, "path", q[0]), _num(where, "path", q[1])) for q in p)
        try:
            objects.append(SceneObject(kind=str(od["kind"]), **okw))
        except ValueError as e:
            raise SceneError(f"{where}: {e}") from None
    if len(raw_objs) > MAX_OBJECTS:
        raise SceneError(f"{source}: {len(raw_objs)} objects, more than the {MAX_OBJECTS} a scene may hold")
    if len(name) > 200:
        raise SceneError(f"{source}: 'name' is {len(name)} characters long, more than 200")
    try:
        return check_scene_bounds(Scene(
            name=name,
            arena=Arena(shape=shape, **kw),
            wall_height=_num(source, "wall_height", d["wall_height"]),
            wall_brightness=_num(f"{source} [brightness]", "wall", bright.get("wall", 0.0)),
            floor_brightness=_num(f"{source} [brightness]", "floor", bright.get("floor", 1.0)),
            ceiling_brightness=_num(f"{source} [brightness]", "ceiling", bright.get("ceiling", 1.0)),
            wall_stripes=_int(source, "wall_stripes", d.get("wall_stripes", 0)),
            wall_stripe_brightness=_num(source, "wall_stripe_brightness", d.get("wall_stripe_brightness", 1.0)),
            objects=tuple(objects),
            shapes=shapes_from_list(d.get("shapes", []), source),
        ), source)
    except ValueError as e:
        if isinstance(e, SceneError):
            raise
        raise SceneError(f"{source}: {e}") from None


_SHAPE_NUMS = ("x", "y", "facing", "width", "height", "z", "brightness")


def shapes_from_list(raw: Any, source: str) -> tuple[Shape, ...]:
    """The ``[[shapes]]`` tables of a scene file (kind, x, y, facing, width, height, z, brightness)."""
    if not isinstance(raw, list):
        raise SceneError(f"{source}: 'shapes' must be an array of tables ([[shapes]])")
    out = []
    for i, sd in enumerate(raw):
        where = f"{source} shapes[{i}]"
        sd = _table(source, f"shapes[{i}]", sd)
        _unknown(where, sd, set(_SHAPE_NUMS) | {"kind"})
        missing = [k for k in ("kind", "x", "y", "facing", "width", "height", "z") if k not in sd]
        if missing:
            raise SceneError(f"{where}: missing required field(s) {', '.join(missing)}")
        try:
            out.append(Shape(kind=str(sd["kind"]), **{k: _num(where, k, sd[k]) for k in _SHAPE_NUMS if k in sd}))
        except ValueError as e:
            if isinstance(e, SceneError):
                raise
            raise SceneError(f"{where}: {e}") from None
    return tuple(out)


BUILTIN_DIR = Path(__file__).parent / "scenes"


def builtin_scenes() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def load_scene(name_or_path: str | Path) -> Scene:
    """Load a built-in scene by name (``cylinder``) or a TOML file by path."""
    p = Path(name_or_path)
    if not p.suffix and (BUILTIN_DIR / f"{p.name}.toml").exists() and not p.exists():
        p = BUILTIN_DIR / f"{p.name}.toml"
    if not p.exists():
        raise SceneError(f"{name_or_path}: no such scene file or built-in scene (built-in: {', '.join(builtin_scenes())})")
    d = safeio.load_toml(p, limit=MAX_SCENE_BYTES, error=SceneError, what="scene file")
    return scene_from_dict(d, str(p))


# ------------------------------------------------------------------ bounds of a loaded scene

MAX_SCENE_BYTES = 1 << 20
MAX_OBJECTS = 10_000
MAX_LENGTH = 1000.0
"""m: no arena, wall or object may be larger (a typo, not a room)."""
MAX_STRIPES = 1000
MAX_SPEED = 100.0
"""m/s, a moving object (the robot's full speed is 0.2 m/s)."""
MAX_WAYPOINTS = 1000
MAX_ANGLE = 1000.0
"""rad, a box's angle (larger values lose precision)."""


def check_scene_bounds(scene: Scene, source: str = "<scene>") -> Scene:
    """Refuse a scene that parses but is nonsense: a room over a kilometre, objects larger
    than the room or outside it, a path leaving the room; each error names the field."""
    a = scene.arena
    for k in ("radius",) if a.shape == "circle" else ("width", "depth"):
        if getattr(a, k) > MAX_LENGTH:
            raise SceneError(f"{source} [arena]: '{k}' {getattr(a, k):g} m is more than {MAX_LENGTH:g} m")
    if scene.wall_height > MAX_LENGTH:
        raise SceneError(f"{source}: 'wall_height' {scene.wall_height:g} m is more than {MAX_LENGTH:g} m")
    span = 2 * a.half_extent
    for i, o in enumerate(scene.objects):
        where = f"{source} objects[{i}] ({o.kind})"
        for k in ("radius", "width", "depth", "thickness", "height", "speed"):
            if getattr(o, k) < 0:
                raise SceneError(f"{where}: '{k}' must be >= 0, got {getattr(o, k):g}")
        for k in ("radius", "width", "depth", "thickness"):
            if getattr(o, k) > span:
                raise SceneError(f"{where}: '{k}' {getattr(o, k):g} m is larger than the arena ({span:g} m across)")
        if o.height > scene.wall_height:
            raise SceneError(f"{where}: 'height' {o.height:g} m is taller than the room ({scene.wall_height:g} m)")
        if o.stripes > MAX_STRIPES:
            raise SceneError(f"{where}: 'stripes' {o.stripes} is more than {MAX_STRIPES}")
        if o.speed > MAX_SPEED:
            raise SceneError(f"{where}: 'speed' {o.speed:g} m/s is more than {MAX_SPEED:g} m/s")
        if abs(o.angle) > MAX_ANGLE:
            raise SceneError(f"{where}: 'angle' {o.angle:g} rad is beyond +-{MAX_ANGLE:g}")
        if len(o.path) > MAX_WAYPOINTS:
            raise SceneError(f"{where}: 'path' has {len(o.path)} waypoints, more than {MAX_WAYPOINTS}")
        grace = o.thickness / 2 + 1e-9 if o.kind == "wall" else 1e-9
        points = [("x, y", (o.x, o.y))] + ([("x2, y2", (o.x2, o.y2))] if o.kind == "wall" else [])
        points += [(f"path[{j}]", p) for j, p in enumerate(o.path)]
        for what, (px, py) in points:
            if _outside(a, px, py) > grace:
                raise SceneError(f"{where}: '{what}' ({px:g}, {py:g}) lies outside the arena "
                                 f"({a.shape} {a.radius:g} m)" if a.shape == "circle" else
                                 f"{where}: '{what}' ({px:g}, {py:g}) lies outside the arena "
                                 f"({a.width:g} m x {a.depth:g} m)")
    return scene


def _outside(a: Arena, x: float, y: float) -> float:
    """How far (x, y) lies outside the arena (<= 0 inside)."""
    if a.shape == "circle":
        return math.hypot(x, y) - a.radius
    return max(abs(x) - a.width / 2, abs(y) - a.depth / 2)


def cylinder() -> Scene:
    """The paper's room: a closed cylinder, black walls, white floor and ceiling."""
    return load_scene("cylinder")
