"""The plain scalar reference of the simulation: one robot, one ray at a time, in ``math``.

Each function restates a rule of ``sim.vision``, ``sim.physics``, ``sim.collision`` or
``sim.touch`` for a single robot (or ray) with its own geometry — a ray's 3-D parameter
to every surface, the nearest positive hit winning — so the tests can check the
batched, compiled code against an independent reading of the model, and ``rig bench``
can time the step a one-robot-at-a-time simulator would take. Rooms without objects.
"""

from __future__ import annotations

import math

from rig.interface import STEEPEST_RAY
from rig.scene import Arena, Scene
from sim.physics import SimParams

HALF_PI = math.pi / 2


def wrap(a: float) -> float:
    """An angle wrapped into [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ------------------------------------------------------------------ vision


def ref_ray(scene: Scene, x: float, y: float, eye: float, az: float, el: float) -> float:
    """Brightness of the first surface a ray from (x, y, eye) meets (azimuth, elevation)."""
    dx, dy, dz = math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)
    hits = []
    if dz > 0:
        hits.append(((scene.wall_height - eye) / dz, "ceiling"))
    if dz < 0:
        hits.append(((0.0 - eye) / dz, "floor"))
    a = scene.arena
    if a.shape == "circle":
        qa = dx * dx + dy * dy
        qb = 2 * (x * dx + y * dy)
        qc = x * x + y * y - a.radius ** 2
        t = (-qb + math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
        hits.append((t, "wall"))
    else:
        for plane, d, p in ((a.width / 2, dx, x), (-a.width / 2, dx, x), (a.depth / 2, dy, y), (-a.depth / 2, dy, y)):
            if d != 0:
                t = (plane - p) / d
                if t > 0:
                    hits.append((t, "wall"))
    t, what = min(hits)
    if what == "ceiling":
        return scene.ceiling_brightness
    if what == "floor":
        return scene.floor_brightness
    if scene.wall_stripes == 0:
        return scene.wall_brightness
    hx, hy = x + t * dx, y + t * dy
    if a.shape == "circle":
        pos, period = math.atan2(hy, hx) % (2 * math.pi), 2 * math.pi
    else:
        pos, period = ref_perimeter(a, hx, hy), 2 * (a.width + a.depth)
    sector = int(pos // (period / (2 * scene.wall_stripes)))
    return scene.wall_stripe_brightness if sector % 2 else scene.wall_brightness


def ref_perimeter(a: Arena, hx: float, hy: float) -> float:
    """Walk the rectangle CCW from (w/2, 0): the arc length to the hit point."""
    hw, hd = a.width / 2, a.depth / 2
    corners = [(hw, 0.0), (hw, hd), (-hw, hd), (-hw, -hd), (hw, -hd), (hw, 0.0)]
    run = 0.0
    best = (math.inf, 0.0)
    for (x0, y0), (x1, y1) in zip(corners, corners[1:]):
        seg = math.hypot(x1 - x0, y1 - y0)
        u = max(0.0, min(1.0, ((hx - x0) * (x1 - x0) + (hy - y0) * (y1 - y0)) / seg ** 2))
        dist = math.hypot(x0 + u * (x1 - x0) - hx, y0 + u * (y1 - y0) - hy)
        if dist < best[0]:
            best = (dist, run + u * seg)
        run += seg
    return best[1]


def ref_receptor(scene: Scene, pose, acceptance: float, direction: float, grid: int, eye: float,
                 elevation: float = 0.0) -> float:
    """A receptor's unnoised value: the mean of its grid × grid rays, cast one by one,
    its axis ``elevation`` rad above the horizontal."""
    total = 0.0
    for i in range(grid):
        for j in range(grid):
            du = (j + 0.5) / grid * acceptance - acceptance / 2
            dv = (i + 0.5) / grid * acceptance - acceptance / 2
            el = max(-STEEPEST_RAY, min(STEEPEST_RAY, dv + elevation))
            total += ref_ray(scene, pose[0], pose[1], eye, pose[2] + direction + du, el)
    return total / grid ** 2


# ------------------------------------------------------------------ the body


def ref_rate(signal: float) -> float:
    """A motor signal's wheel rate: the nearest of the five, ties to the faster."""
    s = 0.0 if signal != signal else max(-1.0, min(1.0, signal))
    mag = 1.0 if abs(s) >= 0.75 else 0.5 if abs(s) >= 0.25 else 0.0
    return math.copysign(mag, s) if mag else 0.0


def ref_drive(pose, rates, params: SimParams, wheel=(0.0, 0.0), heading: float | None = None):
    """The pose after one control period and the forward speed: the wheels' arc about the
    axle midpoint, each wheel's speed times (1 + wheel_noise·z), heading noise if moving."""
    rp = params.robot
    x, y, th = pose
    left = rates[0] * rp.full_speed * (1.0 + rp.wheel_noise * wheel[0])
    right = rates[1] * rp.full_speed * (1.0 + rp.wheel_noise * wheel[1])
    v = 0.5 * (left + right)
    dth = (right - left) / rp.wheel_base * rp.control_period
    ax, ay = x + rp.axle_offset * math.cos(th), y + rp.axle_offset * math.sin(th)
    if abs(dth) < 1e-9:
        fwd, side = v * rp.control_period, 0.5 * v * rp.control_period * dth
    else:
        fwd, side = v * rp.control_period * math.sin(dth) / dth, v * rp.control_period * (1 - math.cos(dth)) / dth
    ax += fwd * math.cos(th) - side * math.sin(th)
    ay += fwd * math.sin(th) + side * math.cos(th)
    th2 = th + dth
    x2, y2 = ax - rp.axle_offset * math.cos(th2), ay - rp.axle_offset * math.sin(th2)
    th2 = math.atan2(math.sin(th2), math.cos(th2))
    if heading is not None and (rates[0] != 0 or rates[1] != 0):
        th2 = wrap(th2 + rp.heading_noise * heading)
    return (x2, y2, th2), v


def _walls(a: Arena, x: float, y: float) -> list[tuple[float, float, float]]:
    """(clearance, outward normal x, y) of each wall of the room at (x, y)."""
    if a.shape == "circle":
        rho = math.hypot(x, y)
        return [(a.radius - rho, x / rho if rho > 0 else 1.0, y / rho if rho > 0 else 0.0)]
    hw, hd = a.width / 2, a.depth / 2
    return [(hw - x, 1.0, 0.0), (hd - y, 0.0, 1.0), (x + hw, -1.0, 0.0), (y + hd, 0.0, -1.0)]


def ref_collide(a: Arena, pose, forward: float, params: SimParams, bounce: float | None = None):
    """The wall rules for one proposed pose: (final pose, kind, wall normal angle, heading
    when struck). Kind 0 none, 1 reflect, 2 rotate to normal, 3 skid, 4 block."""
    r = params.robot.radius
    x, y, th = pose
    clear, nx, ny = max(_walls(a, x, y), key=lambda w: r - w[0])
    pen = r - clear
    if pen <= 0:
        return (x, y, th), 0, math.atan2(ny, nx), th
    normal = math.atan2(ny, nx)
    delta = wrap((th + math.pi if forward < 0 else th) - normal)
    phi = abs(delta)
    speed = abs(forward) * math.cos(phi)
    driven = forward != 0 and phi < HALF_PI
    turn, kind = 0.0, 4
    if driven and speed >= params.fast_speed and phi <= params.reflect_angle:
        turn = -2.0 * delta + (math.pi if params.wall_response == "reflect" else 0.0)
        kind, turn = 1, turn + (params.reflect_noise * bounce if bounce is not None else 0.0)
        pen *= 1.0 + params.restitution
    elif driven and phi <= params.normal_angle:
        kind, turn = 2, -math.copysign(min(phi, params.max_turn), delta)
    elif driven:
        kind, turn = 3, math.copysign(min(HALF_PI - phi, params.max_turn), delta)
    x, y, th2 = x - pen * nx, y - pen * ny, wrap(th + turn)
    if a.shape == "circle":
        free = a.radius - r
        rho = math.hypot(x, y)
        if rho > free:
            x, y = x * free / rho, y * free / rho
    else:
        x = max(-(a.width / 2 - r), min(a.width / 2 - r, x))
        y = max(-(a.depth / 2 - r), min(a.depth / 2 - r, y))
    return (x, y, th2), kind, normal, th


def ref_touch(a: Arena, pose, params: SimParams, kind: int = 0, normal: float = 0.0, struck: float = 0.0) -> list[float]:
    """The six touch readings at a final pose, after a step whose wall strike was ``kind``."""
    rp = params.robot
    x, y, th = pose
    front = back = False
    for clear, nx, ny in _walls(a, x, y):
        if clear <= rp.radius + params.contact_gap:
            if abs(wrap(math.atan2(ny, nx) - th)) <= HALF_PI:
                front = True
            else:
                back = True
    if kind:
        if abs(wrap(normal - struck)) <= HALF_PI:
            front = True
        else:
            back = True
    out = [float(front), float(back)]
    reach = rp.radius + rp.whisker_reach
    w = rp.whisker_angle
    for bearing in (w, -w, math.pi - w, -(math.pi - w)):
        tx, ty = x + reach * math.cos(th + bearing), y + reach * math.sin(th + bearing)
        out.append(float(min(c for c, _, _ in _walls(a, tx, ty)) < 0))
    return out


def ref_robot_step(scene: Scene, pose, motors, acceptance: float, directions, grid: int, params: SimParams,
                   noise=None, elevations=(), acceptances=()):
    """One robot's whole step, one ray at a time: rates, drive, walls, touch, eyes.

    ``noise`` = (wheel pair, heading, bounce, eye values) standard normals, or None for
    a noiseless step. Returns (pose, touch, eyes)."""
    rp = params.robot
    wheel, heading, bounce, eye_z = noise if noise is not None else ((0.0, 0.0), None, None, None)
    rates = (ref_rate(motors[0]), ref_rate(motors[1]))
    proposed, forward = ref_drive(pose, rates, params, wheel, heading)
    final, kind, normal, struck = ref_collide(scene.arena, proposed, forward, params, bounce)
    touch = ref_touch(scene.arena, final, params, kind, normal, struck)
    eyes = []
    for i, d in enumerate(directions):
        v = ref_receptor(scene, final, acceptances[i] if len(acceptances) else acceptance, d, grid, rp.eye_height,
                         elevations[i] if len(elevations) else 0.0)
        if eye_z is not None:
            v = max(0.0, min(1.0, v + rp.receptor_noise * eye_z[i]))
            q = rp.brightness_levels - 1
            v = round(v * q) / q
        eyes.append(v)
    return final, touch, eyes


def ref_clearance(scene: Scene, x: float, y: float, t: float = 0.0, *, walls: bool = False) -> float:
    """Exact distance from (x, y) to the nearest solid object's footprint at time ``t``
    (negative inside), and with ``walls`` to the room's walls too — one point at a time."""
    a = scene.arena
    best = math.inf
    if walls:
        best = a.radius - math.hypot(x, y) if a.shape == "circle" else min(a.width / 2 - abs(x), a.depth / 2 - abs(y))
    for o in scene.objects:
        if o.kind == "mark":
            continue
        cx, cy = o.position_at(t)
        if o.kind == "cylinder":
            best = min(best, math.hypot(x - cx, y - cy) - o.radius)
            continue
        if o.kind == "box":
            mx, my, hw, hd, ang = cx, cy, o.width / 2, o.depth / 2, o.angle
        else:
            ex, ey = o.x2 + cx - o.x, o.y2 + cy - o.y
            mx, my = (cx + ex) / 2, (cy + ey) / 2
            hw, hd, ang = math.hypot(ex - cx, ey - cy) / 2, o.thickness / 2, math.atan2(ey - cy, ex - cx)
        ca, sa = math.cos(ang), math.sin(ang)
        qx = abs((x - mx) * ca + (y - my) * sa) - hw
        qy = abs(-(x - mx) * sa + (y - my) * ca) - hd
        best = min(best, math.hypot(max(qx, 0), max(qy, 0)) + min(max(qx, qy), 0))
    return best
