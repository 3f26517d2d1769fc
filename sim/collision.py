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
  by the original direction of motion) plus ``reflect_noise``·N(0, 1).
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rig.scene import Arena
from sim.physics import SimParams, wrap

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
    if reflect_noise is not None:
        bounce = bounce + params.reflect_noise * reflect_noise
    turn = np.where(reflect, bounce, turn)
    impact_heading = th.copy()
    out[:, 2] = wrap(th + turn)
    return Impact(kind, normal, impact_heading, np.where(driven, speed, 0.0))
