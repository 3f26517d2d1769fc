"""Collisions of the cylindrical robot with the room's walls (paper §3.2.2), batched over robots.

After the drive proposes a pose, a robot whose body (a circle of ``radius``) would
cross a wall has struck it. What happens depends on how the wheels were driving it,
judged at the wall's outward normal n. Its *leading end* is the front when the wheels
drive forward and the back when they drive backward; the *incidence* φ is the angle
between the leading end's direction and n (0 = square on, π/2 = parallel), and the
*speed into the wall* is |forward speed|·cos φ.

- Leading end driven into the wall (cos φ > 0), fast and near-normal (speed into the
  wall ≥ ``fast_speed``, φ ≤ ``reflect_angle``): a noisy reflection. The overshoot
  into the wall is undone and ``restitution`` of it bounced back, and the heading is
  reflected about the normal (an axis at n + δ turns to n − δ: a rotation of −2δ set
  by the original direction of motion) plus ``reflect_noise``·N(0, 1). That is
  ``wall_response = "mirror"``; with ``"reflect"`` the direction of motion is reflected
  instead (the component along n reversed, a rotation of π − 2δ), so the robot leaves
  the wall with its leading end pointing away from it, as a ball bounces.
- Leading end driven into the wall, otherwise, φ ≤ ``normal_angle``: the overshoot
  is removed (the robot slides along the wall by the tangential part of its motion)
  and it rotates toward the normal.
- Leading end driven into the wall, φ > ``normal_angle``: the same slide, and it skids
  round toward parallel to the wall.
- Otherwise (the body swung into the wall while turning on the spot, or its tail
  touched it while driving off): the wall only blocks, the overshoot is removed and
  the heading the wheels gave is kept, so a robot against a wall can always turn away.

The rotations of the rotate and skid cases are bounded by ``turn_rate ×
control_period`` per step and are about the body's centre (which never moves the body
into the wall). Finally every body is projected inside the room, so no robot ends a
step in a wall. A rectangle's four walls are treated alike; in a corner the deeper
wall sets the response and the projection clears the other. ``respond`` holds the rules
for any surface, so obstacles (``sim.obstacles``) use them with their contact normal.

``wall_contact_compiled`` and ``respond_compiled`` are ``collide`` as numba kernels for
SimRig's compiled step (the normal's angle, numpy's ``arctan2``, is computed between
them, see ``sim.physics``); they agree with ``collide`` bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rig.scene import Arena
from sim.physics import SimParams, _wrap, wrap

NONE, REFLECT, TO_NORMAL, SKID, BLOCK = 0, 1, 2, 3, 4
"""Collision kinds reported per robot and step."""


def walls(arena: Arena, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clearance of points (x, y) from each wall (m; negative outside) and the walls'
    outward unit normals there: three arrays shaped (walls, *x.shape)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if arena.shape == "circle":
        rho = np.hypot(x, y)
        safe = np.where(rho > 0, rho, 1.0)
        nx = np.where(rho > 0, x / safe, 1.0)
        ny = np.where(rho > 0, y / safe, 0.0)
        return (arena.radius - rho)[None], nx[None], ny[None]
    hw, hd = arena.width / 2, arena.depth / 2
    clear = np.stack([hw - x, hd - y, x + hw, y + hd])
    one = np.ones_like(x)
    zero = np.zeros_like(x)
    return clear, np.stack([one, zero, -one, zero]), np.stack([zero, one, zero, -one])


def body_clearance(arena: Arena, poses: np.ndarray, radius: float) -> np.ndarray:
    """Gap (m) between each robot's body and the nearest wall; negative = in a wall."""
    clear, _, _ = walls(arena, poses[:, 0], poses[:, 1])
    return clear.min(axis=0) - radius


def project_inside(arena: Arena, poses: np.ndarray, radius: float) -> None:
    """Move every body that crosses a wall back onto it, in place (headings unchanged)."""
    if arena.shape == "circle":
        free = arena.radius - radius
        rho = np.hypot(poses[:, 0], poses[:, 1])
        scale = np.where(rho > free, free / np.where(rho > 0, rho, 1.0), 1.0)
        poses[:, 0] *= scale
        poses[:, 1] *= scale
    else:
        hw, hd = arena.width / 2 - radius, arena.depth / 2 - radius
        np.clip(poses[:, 0], -hw, hw, out=poses[:, 0])
        np.clip(poses[:, 1], -hd, hd, out=poses[:, 1])


@dataclass(frozen=True)
class Impact:
    """What happened at the walls in one step, per robot (arrays of shape (n,))."""

    kind: np.ndarray        # NONE, REFLECT, TO_NORMAL, SKID or BLOCK
    normal: np.ndarray      # angle of the wall's outward normal at the impact (rad)
    heading: np.ndarray     # the heading the robot had when it struck
    speed: np.ndarray       # its centre's speed into the wall (m/s)

    @property
    def hit(self) -> np.ndarray:
        return self.kind != NONE


def collide(
    arena: Arena,
    after: np.ndarray,
    forward: np.ndarray,
    params: SimParams,
    reflect_noise: np.ndarray | None = None,
) -> tuple[np.ndarray, Impact]:
    """Resolve wall collisions of the proposed poses ``after`` (n, 3) of robots whose
    wheels drove at ``forward`` (n,) m/s (``sim.physics.drive`` gives both).

    Returns the final poses (n, 3), every body inside the room, and the ``Impact``.
    ``reflect_noise`` (n,) standard normal draws scale ``params.reflect_noise``; None
    makes reflections exact.
    """
    r = params.robot.radius
    out = np.array(after, dtype=float, copy=True)
    n = out.shape[0]
    clear, nx_all, ny_all = walls(arena, out[:, 0], out[:, 1])
    pen_all = r - clear
    j = np.argmax(pen_all, axis=0)
    idx = np.arange(n)
    pen = pen_all[j, idx]
    if not (pen > 0).any():
        zero = np.zeros(n)
        return out, Impact(np.zeros(n, dtype=np.int8), zero, out[:, 2].copy(), zero)
    impact = respond(out, pen, nx_all[j, idx], ny_all[j, idx], forward, params, reflect_noise)
    project_inside(arena, out, r)
    return out, impact


def respond(
    out: np.ndarray,
    pen: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    forward: np.ndarray,
    params: SimParams,
    reflect_noise: np.ndarray | None = None,
) -> Impact:
    """The collision rules, in place on poses ``out`` (n, 3), for bodies that overlap a
    surface by ``pen`` (n,) m (> 0 = struck) along the unit normal (``nx``, ``ny``)
    pointing from the body into the surface: a room wall's outward normal, or the
    contact normal of an obstacle (``sim.obstacles``). Returns the ``Impact``; the
    overshoot along the normal is removed (a reflection bounces back part of it)."""
    x, y, th = out[:, 0], out[:, 1], out[:, 2]
    hit = pen > 0
    normal = np.arctan2(ny, nx)
    lead = np.where(forward < 0, th + math.pi, th)              # the end the wheels drive ahead
    delta = wrap(lead - normal)                                 # leading end off the normal
    phi = np.abs(delta)
    speed = np.abs(forward) * np.cos(phi)                       # into the wall, m/s
    driven = hit & (forward != 0) & (phi < math.pi / 2)
    reflect = driven & (speed >= params.fast_speed) & (phi <= params.reflect_angle)
    to_normal = driven & ~reflect & (phi <= params.normal_angle)
    skid = driven & ~reflect & ~to_normal
    kind = np.select([reflect, to_normal, skid, hit], [REFLECT, TO_NORMAL, SKID, BLOCK], NONE).astype(np.int8)

    push = np.where(hit, pen * (1.0 + params.restitution * reflect), 0.0)
    x -= push * nx
    y -= push * ny
    mt = params.max_turn
    turn = np.where(to_normal, -np.sign(delta) * np.minimum(phi, mt), 0.0)
    turn = np.where(skid, np.sign(delta) * np.minimum(math.pi / 2 - phi, mt), turn)
    bounce = -2.0 * delta
    if params.wall_response == "reflect":
        bounce = bounce + math.pi
    if reflect_noise is not None:
        bounce = bounce + params.reflect_noise * reflect_noise
    turn = np.where(reflect, bounce, turn)
    impact_heading = th.copy()
    out[:, 2] = wrap(th + turn)
    return Impact(kind, normal, impact_heading, np.where(driven, speed, 0.0))


# ------------------------------------------------------------------ the compiled walls

CIRCLE, RECTANGLE = 0, 1
"""Arena shape codes of the compiled kernels."""


def arena_constants(arena: Arena, params: SimParams) -> tuple[int, np.ndarray]:
    """The arena's shape code and the constants the compiled wall kernels read, in their order."""
    rp = params.robot
    if arena.shape == "circle":
        shape, a, b = CIRCLE, arena.radius, 0.0
    else:
        shape, a, b = RECTANGLE, arena.width / 2, arena.depth / 2
    return shape, np.array([a, b, rp.radius, params.fast_speed, params.reflect_angle, params.normal_angle,
                            params.restitution, params.max_turn, params.reflect_noise, rp.radius + params.contact_gap,
                            rp.radius + rp.whisker_reach, rp.whisker_angle,
                            1.0 if params.wall_response == "reflect" else 0.0])


@njit(cache=True, nogil=True, error_model="numpy")
def _deepest_wall(shape, c, x, y):
    """(penetration, nx, ny) of the wall the body at (x, y) crosses most: ``walls`` and
    ``collide``'s argmax over them (the first wall of the deepest)."""
    r = c[2]
    if shape == CIRCLE:
        rho = math.hypot(x, y)
        if rho > 0.0:
            return r - (c[0] - rho), x / rho, y / rho
        return r - (c[0] - rho), 1.0, 0.0
    hw = c[0]
    hd = c[1]
    best = r - (hw - x)
    nx, ny = 1.0, 0.0
    p = r - (hd - y)
    if p > best:
        best, nx, ny = p, 0.0, 1.0
    p = r - (x + hw)
    if p > best:
        best, nx, ny = p, -1.0, 0.0
    p = r - (y + hd)
    if p > best:
        best, nx, ny = p, 0.0, -1.0
    return best, nx, ny


@njit(cache=True, nogil=True, error_model="numpy")
def wall_contact_compiled(shape, c, poses, pen, normal):
    """How far each proposed body crosses its deepest wall (``pen`` (n,), > 0 = struck)
    and that wall's outward normal (``normal`` (2, n)); True if any robot struck."""
    hit = False
    for r in range(poses.shape[0]):
        p, nx, ny = _deepest_wall(shape, c, poses[r, 0], poses[r, 1])
        pen[r] = p
        normal[0, r] = nx
        normal[1, r] = ny
        if p > 0.0:
            hit = True
    return hit


@njit(cache=True, nogil=True, error_model="numpy")
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def respond_compiled(shape, c, poses, pen, normal, angle, forward, bounce, noisy, kind, heading, speed):
    """``respond`` then ``project_inside``, in place on ``poses``, for the walls found by
    ``wall_contact_compiled`` (``angle`` = arctan2 of their normals). Writes the Impact's
    ``kind``, ``heading`` and ``speed``; ``bounce`` (n,) standard normals read when ``noisy``.
    A circle's ``normal`` is then overwritten with the normal where each body ended."""
    half_pi = math.pi / 2
    fast_speed, reflect_angle, normal_angle = c[3], c[4], c[5]
    restitution, mt, reflect_noise = c[6], c[7], c[8]
    for r in range(poses.shape[0]):
        th = poses[r, 2]
        nx = normal[0, r]
        ny = normal[1, r]
        hit = pen[r] > 0.0
        f = forward[r]
        lead = th + math.pi if f < 0.0 else th
        delta = _wrap(lead - angle[r])
        phi = abs(delta)
        sp = abs(f) * math.cos(phi)
        driven = hit and f != 0.0 and phi < half_pi
        reflect = driven and sp >= fast_speed and phi <= reflect_angle
        to_normal = driven and not reflect and phi <= normal_angle
        skid = driven and not reflect and not to_normal
        if reflect:
            kind[r] = 1
        elif to_normal:
            kind[r] = 2
        elif skid:
            kind[r] = 3
        elif hit:
            kind[r] = 4
        else:
            kind[r] = 0
        push = pen[r] * (1.0 + restitution * (1.0 if reflect else 0.0)) if hit else 0.0
        poses[r, 0] = poses[r, 0] - push * nx
        poses[r, 1] = poses[r, 1] - push * ny
        turn = -_sign(delta) * min(phi, mt) if to_normal else 0.0
        if skid:
            turn = _sign(delta) * min(half_pi - phi, mt)
        if reflect:
            turn = -2.0 * delta
            if c[12] != 0.0:
                turn = turn + math.pi
            if noisy:
                turn = turn + reflect_noise * bounce[r]
        heading[r] = th
        poses[r, 2] = _wrap(th + turn)
        speed[r] = sp if driven else 0.0
    project_compiled(shape, c, poses)
    if shape == CIRCLE:  # the wall's normal where the bodies ended, for touch
        for r in range(poses.shape[0]):
            _, normal[0, r], normal[1, r] = _deepest_wall(shape, c, poses[r, 0], poses[r, 1])


@njit(cache=True, nogil=True, error_model="numpy")
def project_compiled(shape, c, poses):
    """``project_inside`` in place."""
    r = c[2]
    if shape == CIRCLE:
        free = c[0] - r
        for i in range(poses.shape[0]):
            rho = math.hypot(poses[i, 0], poses[i, 1])
            if rho > free:
                scale = free / (rho if rho > 0.0 else 1.0)
            else:
                scale = 1.0
            poses[i, 0] = poses[i, 0] * scale
            poses[i, 1] = poses[i, 1] * scale
    else:
        hw = c[0] - r
        hd = c[1] - r
        for i in range(poses.shape[0]):
            poses[i, 0] = min(max(poses[i, 0], -hw), hw)
            poses[i, 1] = min(max(poses[i, 1], -hd), hd)
