"""Vision with objects: the grid ray caster against an independent scalar reference, and
what a robot must see of posts, marks, stripes and moving objects."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, stack_optics
from rig.scene import Arena, Scene, SceneObject, cylinder
from sim.raycast import cast_columns
from sim.reference import ref_perimeter
from sim.vision import cast_rays, cast_world, receptor_values, wall_hits
from sim.world import world_for

EYE = 0.15


# ------------------------------------------------------------------ the scalar reference
# One 3-D ray at a time in plain python: ray parameter t to every face (arena wall,
# floor, ceiling, each object's side faces and top), the nearest positive wins.


def _top(o: SceneObject, scene: Scene) -> float:
    return scene.wall_height if o.height == 0 or o.height >= scene.wall_height else o.height


def _rect_of(o: SceneObject, cx: float, cy: float):
    if o.kind == "box":
        return cx, cy, o.width / 2, o.depth / 2, o.angle
    ex, ey = o.x2 + cx - o.x, o.y2 + cy - o.y
    return (cx + ex) / 2, (cy + ey) / 2, math.hypot(ex - cx, ey - cy) / 2, o.thickness / 2, math.atan2(ey - cy, ex - cx)


def _stripe(o: SceneObject, pos: float, period: float) -> float:
    if o.stripes == 0:
        return o.brightness
    sector = min(int(pos // (period / (2 * o.stripes))), 2 * o.stripes - 1)
    return o.stripe_brightness if sector % 2 else o.brightness


def _box_perimeter(hw: float, hd: float, px: float, py: float) -> float:
    """Arc length CCW round a w×d rectangle from the middle of its +x face to (px, py)."""
    return ref_perimeter(Arena("rectangle", width=2 * hw, depth=2 * hd), px, py)


def object_hits(o: SceneObject, scene: Scene, t_now: float, p, d):
    """(t, brightness) of every face of solid ``o`` the ray p + t·d meets."""
    cx, cy = o.position_at(t_now)
    h = _top(o, scene)
    out = []
    if o.kind == "cylinder":
        qa = d[0] ** 2 + d[1] ** 2
        qb = 2 * ((p[0] - cx) * d[0] + (p[1] - cy) * d[1])
        qc = (p[0] - cx) ** 2 + (p[1] - cy) ** 2 - o.radius ** 2
        disc = qb * qb - 4 * qa * qc
        if qa > 0 and disc >= 0:
            t = (-qb - math.sqrt(disc)) / (2 * qa)
            z = p[2] + t * d[2]
            if t > 0 and 0 <= z <= h:
                hx, hy = p[0] + t * d[0], p[1] + t * d[1]
                out.append((t, _stripe(o, math.atan2(hy - cy, hx - cx) % (2 * math.pi), 2 * math.pi)))
        if d[2] < 0:
            t = (h - p[2]) / d[2]
            if t > 0 and math.hypot(p[0] + t * d[0] - cx, p[1] + t * d[1] - cy) <= o.radius:
                out.append((t, o.brightness))
        return out
    mx, my, hw, hd, ang = _rect_of(o, cx, cy)
    ca, sa = math.cos(ang), math.sin(ang)
    lp = ((p[0] - mx) * ca + (p[1] - my) * sa, -(p[0] - mx) * sa + (p[1] - my) * ca)
    ld = (d[0] * ca + d[1] * sa, -d[0] * sa + d[1] * ca)
    for axis, half, other in ((0, hw, hd), (1, hd, hw)):
        if ld[axis] == 0:
            continue
        for sign in (1, -1):
            t = (sign * half - lp[axis]) / ld[axis]
            q = lp[1 - axis] + t * ld[1 - axis]
            z = p[2] + t * d[2]
            if t > 0 and abs(q) <= other and 0 <= z <= h:
                px, py = lp[0] + t * ld[0], lp[1] + t * ld[1]
                if o.kind == "wall":
                    b = _stripe(o, min(max(px + hw, 0), 2 * hw), 2 * hw)
                else:
                    b = _stripe(o, _box_perimeter(hw, hd, px, py), 4 * (hw + hd))
                out.append((t, b))
    if d[2] < 0:
        t = (h - p[2]) / d[2]
        px, py = lp[0] + t * ld[0], lp[1] + t * ld[1]
        if t > 0 and abs(px) <= hw and abs(py) <= hd:
            out.append((t, o.brightness))
    return out


def ref_ray(scene: Scene, x: float, y: float, eye: float, az: float, el: float, t_now: float = 0.0) -> float:
    d = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    p = (x, y, eye)
    hits = []
    if d[2] > 0:
        hits.append(((scene.wall_height - eye) / d[2], "ceiling"))
    if d[2] < 0:
        hits.append((-eye / d[2], "floor"))
    a = scene.arena
    if a.shape == "circle":
        qa, qb = d[0] ** 2 + d[1] ** 2, 2 * (x * d[0] + y * d[1])
        qc = x * x + y * y - a.radius ** 2
        t_wall = (-qb + math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
        pos, period = math.atan2(y + t_wall * d[1], x + t_wall * d[0]) % (2 * math.pi), 2 * math.pi
    else:
        t_wall = min((plane - pp) / dd for plane, dd, pp in ((a.width / 2, d[0], x), (-a.width / 2, d[0], x),
                                                            (a.depth / 2, d[1], y), (-a.depth / 2, d[1], y))
                     if dd != 0 and (plane - pp) / dd > 0)
        pos = _box_perimeter(a.width / 2, a.depth / 2, x + t_wall * d[0], y + t_wall * d[1])
        period = 2 * (a.width + a.depth)
    wall = scene.wall_brightness
    if scene.wall_stripes and int(pos // (period / (2 * scene.wall_stripes))) % 2:
        wall = scene.wall_stripe_brightness
    hits.append((t_wall, wall))
    for o in scene.objects:
        if o.kind != "mark":
            hits.extend(object_hits(o, scene, t_now, p, d))
    t, what = min(hits, key=lambda h: h[0])
    if what == "ceiling":
        return scene.ceiling_brightness
    if what == "floor":
        fx, fy = x + t * d[0], y + t * d[1]
        b = scene.floor_brightness
        for o in scene.objects:                       # later marks are painted over earlier ones
            if o.kind == "mark":
                mx, my = o.position_at(t_now)
                if (fx - mx) ** 2 + (fy - my) ** 2 <= o.radius ** 2:
                    b = o.brightness
        return b
    return what


def ref_clearance(scene: Scene, x: float, y: float, t_now: float = 0.0) -> float:
    """Distance from (x, y) to the nearest solid footprint (negative inside one)."""
    best = math.inf
    for o in scene.objects:
        if o.kind == "mark":
            continue
        cx, cy = o.position_at(t_now)
        if o.kind == "cylinder":
            best = min(best, math.hypot(x - cx, y - cy) - o.radius)
            continue
        mx, my, hw, hd, ang = _rect_of(o, cx, cy)
        ca, sa = math.cos(ang), math.sin(ang)
        qx = abs((x - mx) * ca + (y - my) * sa) - hw
        qy = abs(-(x - mx) * sa + (y - my) * ca) - hd
        best = min(best, math.hypot(max(qx, 0), max(qy, 0)) + min(max(qx, qy), 0))
    return best


# ------------------------------------------------------------------ scenes


def clutter(arena: Arena, n: int, seed: int, wall_height: float = 0.5) -> Scene:
    """Random cylinders, boxes, walls and marks of assorted heights, stripes and brightness."""
    rng = np.random.default_rng(seed)
    lim = arena.inscribed() * 0.8
    objs = []
    for i in range(n):
        x, y = rng.uniform(-lim, lim, 2)
        kind = ("cylinder", "box", "wall", "mark")[i % 4]
        common = dict(brightness=float(rng.uniform(0, 0.6)), stripe_brightness=float(rng.uniform(0.5, 1)),
                      stripes=int(rng.integers(0, 4)), height=float(rng.choice([0.0, 0.05, 0.1, 0.3, 0.8])))
        if kind == "cylinder":
            objs.append(SceneObject("cylinder", x, y, radius=float(rng.uniform(0.02, 0.1)), **common))
        elif kind == "box":
            objs.append(SceneObject("box", x, y, width=float(rng.uniform(0.03, 0.2)), depth=float(rng.uniform(0.03, 0.2)),
                                    angle=float(rng.uniform(-3, 3)), **common))
        elif kind == "wall":
            a = rng.uniform(-3, 3)
            L = rng.uniform(0.1, 0.4)
            objs.append(SceneObject("wall", x, y, x2=x + L * math.cos(a), y2=y + L * math.sin(a),
                                    thickness=float(rng.uniform(0.01, 0.04)), **common))
        else:
            objs.append(SceneObject("mark", x, y, radius=float(rng.uniform(0.05, 0.3)), brightness=common["brightness"]))
    objs.append(SceneObject("cylinder", 0.2, 0.2, radius=0.06, brightness=0.05,
                            path=((0.2, 0.2), (-0.3, 0.4), (0.0, -0.4)), speed=0.3))
    objs.append(SceneObject("mark", -0.2, 0.0, radius=0.15, brightness=0.3, path=((-0.2, 0.0), (0.3, 0.0)), speed=0.2))
    return Scene("clutter", arena, wall_height, 0.1, 0.9, 0.7, 5, 0.4, tuple(objs))


CLUTTER = {
    "circle": clutter(Arena("circle", radius=1.5), 60, 1),
    "rectangle": clutter(Arena("rectangle", width=2.4, depth=1.6), 40, 2),
}


def free_points(scene: Scene, n: int, rng, t_now: float = 0.0, gap: float = 0.01) -> np.ndarray:
    a = scene.arena
    out = []
    while len(out) < n:
        if a.shape == "circle":
            r, th = (a.radius - 0.05) * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
            x, y = r * math.cos(th), r * math.sin(th)
        else:
            x, y = rng.uniform(-a.width / 2 + 0.05, a.width / 2 - 0.05), rng.uniform(-a.depth / 2 + 0.05, a.depth / 2 - 0.05)
        if ref_clearance(scene, x, y, t_now) > gap:
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return np.array(out)


def read(scene, poses, optics, grid: int = 4, time: float = 0.0):
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    acc, dirs, mask = stack_optics(optics, len(poses))
    return receptor_values(scene, poses, acc, dirs, mask, grid, EYE, 0.0, None, None, time=time)


# ------------------------------------------------------------------ agreement with the reference


@pytest.mark.parametrize("name", sorted(CLUTTER))
@pytest.mark.parametrize("t_now", [0.0, 2.7])
def test_cast_rays_in_a_cluttered_scene_matches_the_scalar_reference(name, t_now):
    scene = CLUTTER[name]
    rng = np.random.default_rng(3)
    p = free_points(scene, 400, rng, t_now)
    el = rng.uniform(-1.3, 1.3, 400)
    got = cast_rays(scene, p[:, 0], p[:, 1], EYE, p[:, 2], el, time=t_now)
    want = [ref_ray(scene, px, py, EYE, az, e, t_now) for (px, py, az), e in zip(p, el)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert len(set(np.round(got, 6))) > 10              # the rays really met many different surfaces


def test_receptor_values_in_a_cluttered_scene_match_the_reference_means():
    scene = CLUTTER["circle"]
    rng = np.random.default_rng(4)
    poses = free_points(scene, 40, rng, 1.0)
    optics = [Optics((1 + rng.integers(16)) * math.pi / 16, tuple(rng.uniform(-math.pi, math.pi, 2)), 4) for _ in poses]
    got = read(scene, poses, optics, 4, time=1.0)
    for p, o, row in zip(poses, optics, got):
        for d, v in zip(o.directions, row):
            off = [(i + 0.5) / 4 * o.acceptance - o.acceptance / 2 for i in range(4)]
            want = np.mean([ref_ray(scene, p[0], p[1], EYE, p[2] + d + du, dv, 1.0) for du in off for dv in off])
            assert v == pytest.approx(want, abs=1e-9)


def test_compiled_and_plain_python_kernels_give_the_same_brightness():
    scene = CLUTTER["rectangle"]
    world = world_for(scene)
    rng = np.random.default_rng(5)
    p = free_points(scene, 60, rng)
    ux, uy = np.cos(p[:, 2]), np.sin(p[:, 2])
    s, wall = wall_hits(scene, p[:, 0], p[:, 1], ux, uy)
    tan_el = np.tan(rng.uniform(-1.2, 1.2, (60, 3)))
    fast = cast_world(world, 0.5, EYE, p[:, 0], p[:, 1], ux, uy, s, wall, tan_el)
    slow = np.empty_like(fast)
    movers, mmarks = world.at(0.5)
    g = world.grid
    cast_columns.py_func(p[:, 0], p[:, 1], ux, uy, s, wall, tan_el, EYE, scene.wall_height, scene.floor_brightness,
                         scene.ceiling_brightness, world.solids, g.params(), g.solid_start, g.solid_items, movers,
                         world.marks, g.mark_start, g.mark_items, mmarks, slow, world.decals)
    np.testing.assert_array_equal(fast, slow)


def test_grid_holds_every_still_object_and_stays_small_per_cell():
    scene = clutter(Arena("circle", radius=2.0), 400, 7)
    w = world_for(scene)
    assert set(np.unique(w.grid.solid_items)) == set(range(w.solids.shape[0]))
    per_cell = np.diff(w.grid.solid_start)
    assert per_cell.mean() < 4


# ------------------------------------------------------------------ what a robot sees


def post_room(x: float = 0.6, brightness: float = 0.0) -> Scene:
    return Scene("post", Arena("circle", radius=1.0), 0.5, 1.0, 1.0, 1.0,
                 objects=(SceneObject("cylinder", x, 0.0, radius=0.05, brightness=brightness),))


def test_a_dark_post_ahead_looks_darker_the_nearer_the_robot_is():
    scene = post_room()
    xs = np.linspace(-0.6, 0.45, 12)
    poses = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], axis=1)
    v = read(scene, poses, Optics(math.pi / 4, (0.0,)))[:, 0]
    assert np.all(np.diff(v) <= 1e-12)
    assert v[-1] < v[0] - 0.3
    assert np.all(read(scene, poses, Optics(math.pi / 4, (math.pi,))) == 1.0)   # white room behind


def test_the_receptor_turned_towards_a_post_reads_darker_than_the_other():
    scene = post_room(0.5)
    left, right = read(scene, [(0.0, 0.0, -0.3)], Optics.paired(math.pi / 4, 0.3))[0]
    assert left < right == 1.0


def test_a_dark_mark_darkens_a_receptor_looking_down_over_it():
    mark = SceneObject("mark", 0.3, 0.0, radius=0.15, brightness=0.0)
    plain = Scene("plain", Arena("circle", radius=1.0), 0.5, 1.0, 1.0, 1.0)
    marked = Scene("marked", plain.arena, 0.5, 1.0, 1.0, 1.0, objects=(mark,))
    down = math.atan2(EYE, 0.3)                     # from the centre, straight at the mark's middle
    assert cast_rays(marked, 0.0, 0.0, EYE, 0.0, -down) == 0.0
    assert cast_rays(marked, 0.0, 0.0, EYE, math.pi, -down) == 1.0
    pose = [(0.3, 0.0, 0.0)]                         # standing over it, a wide field sees the floor round it
    optics = Optics(2.8, (0.0,))
    assert read(marked, pose, optics)[0, 0] < read(plain, pose, optics)[0, 0] - 0.1


def test_a_short_object_is_seen_from_above_on_its_top_and_looked_over():
    box = SceneObject("box", 0.5, 0.0, width=0.2, depth=0.2, height=0.05, brightness=0.2)
    scene = Scene("low", Arena("circle", radius=1.0), 0.5, 0.0, 1.0, 1.0, objects=(box,))
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, -math.atan2(0.1, 0.5)) == 0.2      # lands on its top
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, 0.0) == 0.0                       # looks over it to the wall


def test_a_full_height_object_stands_to_the_ceiling():
    tall = SceneObject("cylinder", 0.4, 0.0, radius=0.1, brightness=0.3)          # height 0
    scene = Scene("tall", Arena("circle", radius=1.0), 0.5, 0.0, 1.0, 1.0, objects=(tall,))
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, math.atan2(0.5 - EYE, 0.31)) == 0.3


@pytest.mark.parametrize("kind", ["cylinder", "box", "wall"])
def test_stripes_alternate_round_and_along_an_object(kind):
    if kind == "cylinder":
        o = SceneObject("cylinder", 0.0, 0.0, radius=0.3, stripes=8, brightness=0.0, stripe_brightness=1.0)
        angles = (np.arange(16) + 0.5) * math.pi / 8
        x, y = 0.8 * np.cos(angles), 0.8 * np.sin(angles)
        az = angles + math.pi
    elif kind == "box":
        o = SceneObject("box", 0.0, 0.0, width=0.4, depth=0.4, stripes=4, brightness=0.0, stripe_brightness=1.0)
        # eight sectors of 0.2 m round the perimeter from the middle of the +x face: look at each in turn
        pts = [(0.2, 0.1), (0.1, 0.2), (-0.1, 0.2), (-0.2, 0.1), (-0.2, -0.1), (-0.1, -0.2), (0.1, -0.2), (0.2, -0.1)]
        normals = [(1, 0), (0, 1), (0, 1), (-1, 0), (-1, 0), (0, -1), (0, -1), (1, 0)]
        x = np.array([p[0] + 0.5 * n[0] for p, n in zip(pts, normals)])
        y = np.array([p[1] + 0.5 * n[1] for p, n in zip(pts, normals)])
        az = np.array([math.atan2(-n[1], -n[0]) for n in normals])
    else:
        o = SceneObject("wall", -0.6, 0.0, x2=0.6, y2=0.0, stripes=6, brightness=0.0, stripe_brightness=1.0)
        x = -0.6 + (np.arange(12) + 0.5) * 0.1
        y = np.full(12, -0.5)
        az = np.full(12, math.pi / 2)
    scene = Scene("striped", Arena("circle", radius=1.0), 0.5, 0.5, 1.0, 1.0, objects=(o,))
    v = cast_rays(scene, x, y, EYE, az, 0.0)
    assert v.tolist() == [float(i % 2) for i in range(len(v))]


def test_a_moving_post_is_seen_where_its_path_has_taken_it():
    mover = SceneObject("cylinder", 0.5, 0.5, radius=0.05, brightness=0.0, path=((0.5, 0.5), (0.5, -0.5)), speed=0.1)
    scene = Scene("mover", Arena("circle", radius=1.0), 0.5, 1.0, 1.0, 1.0, objects=(mover,))
    assert mover.position_at(5.0) == pytest.approx((0.5, 0.0))
    assert mover.position_at(15.0) == pytest.approx((0.5, -0.0))       # back again on the return leg
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, 0.0, time=0.0) == 1.0
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, 0.0, time=5.0) == 0.0
    assert cast_rays(scene, 0.0, 0.0, EYE, math.pi / 4, 0.0, time=0.0) == 0.0


def test_the_empty_room_reads_as_it_did_before_objects():
    scene = cylinder()
    poses = free_points(scene, 50, np.random.default_rng(8))
    marked = Scene("far mark", objects=(SceneObject("mark", 0.9, 0.9, radius=0.01),))   # outside the room, unseen
    optics = Optics.paired(1.2, 0.5)
    np.testing.assert_allclose(read(marked, poses, optics), read(scene, poses, optics), atol=1e-12)


def test_a_moving_object_loops_its_path_back_from_the_last_waypoint_to_the_first():
    o = SceneObject("cylinder", 9.0, 9.0, radius=0.05, path=((0.0, 0.0), (0.4, 0.0), (0.4, 0.3)), speed=0.1)
    # legs 0.4, 0.3 and 0.5 back to the start: a loop of 1.2 m, 12 s
    for t, want in ((0.0, (0.0, 0.0)), (2.0, (0.2, 0.0)), (5.0, (0.4, 0.1)), (9.5, (0.2, 0.15)), (12.0, (0.0, 0.0)),
                    (14.0, (0.2, 0.0))):
        assert o.position_at(t) == pytest.approx(want, abs=1e-12)
    assert SceneObject("cylinder", 0.3, 0.1, radius=0.05, path=((0.0, 0.0), (1.0, 0.0))).position_at(5.0) == (0.3, 0.1)
