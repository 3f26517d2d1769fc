"""The simulated robot's constants and its drive: wheel rates to a noisy new pose (paper §3.2.2).

The body and drive constants are ``rig.interface.RobotParams`` (shared with the gantry
so one genotype means one robot); ``SimParams`` adds the constants only the simulation
has: the collision model of ``sim.collision`` and the touch contact gap. Every physical
constant of the simulated robot is a field of one ``SimParams``.

Motion per control period: each wheel turns at its quantised rate × ``full_speed``,
times ``1 + wheel_noise·N(0, 1)`` (independent per wheel and step, so a stopped wheel
stays stopped); the pose follows the exact differential-drive arc of
``wheel_kinematics`` (turning about the axle midpoint ahead of the centre, the castor
trailing); a robot whose wheels turn then gets ``heading_noise·N(0, 1)`` added to its
heading. Walls are handled afterwards by ``sim.collision``.

``drive_compiled`` and ``turn_compiled`` are ``drive`` as numba kernels for SimRig's
compiled step, split where numpy's ``arctan2`` must run between them: numba's libm
``atan2`` can differ from numpy's in the last bit, while ``sin``, ``cos``, ``hypot``,
``sqrt`` and the wrap's ``%`` agree exactly. Each operation is written in the order
of its numpy twin, so the two give the same poses bit for bit (``tests/sim``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from rig.interface import RobotParams, wheel_kinematics


WALL_RESPONSES = ("mirror", "reflect")
"""The fast, near-normal wall hit (``sim.collision``): the paper's "noisy reflection", two readings."""


@dataclass(frozen=True)
class SimParams:
    """Every constant of the simulated robot: its body (``robot``) and its collisions.

    A collision is *fast* when the speed into the wall, |forward speed|·cos(incidence),
    is at least ``fast_speed``; 0.15 m/s lies between half speed (0.10) and full speed
    (0.20), so a full-speed drive square at a wall is fast and a half-speed one slow.
    The incidence is the angle between the leading end (front driving forward, back
    driving backward) and the wall's outward normal. ``sim.collision`` has the model.
    """

    robot: RobotParams = field(default_factory=RobotParams)
    fast_speed: float = 0.15                   # m/s into the wall: at or above, a hit is fast
    reflect_angle: float = math.radians(30)    # fast hits at most this far off normal reflect
    normal_angle: float = math.radians(45)     # other hits: below rotate to normal, above skid parallel
    turn_rate: float = 3.0                     # rad/s, the bound on rotation while at the wall
    restitution: float = 0.5                   # fraction of the overshoot a reflection bounces back
    reflect_noise: float = 0.1                 # rad s.d. added to the heading in a reflection
    contact_gap: float = 0.002                 # m, a body this close to a wall touches it
    wall_response: str = "mirror"              # fast hit: "mirror" the heading about the normal, or
                                               # "reflect" the motion so the robot leaves the wall
    pose_grid: bool = False                    # poses on the 2^-16 m / 2π·2^-14 rad lattice (sim.lattice)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, RobotParams):
            raise TypeError(f"SimParams.robot must be a RobotParams, got {type(self.robot).__name__}")
        for name in ("fast_speed", "turn_rate", "reflect_noise", "contact_gap"):
            if getattr(self, name) < 0:
                raise ValueError(f"SimParams.{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.restitution <= 1.0:
            raise ValueError(f"SimParams.restitution must be in [0, 1], got {self.restitution!r}")
        if self.wall_response not in WALL_RESPONSES:
            raise ValueError(f"SimParams.wall_response must be one of {', '.join(WALL_RESPONSES)}, "
                             f"got {self.wall_response!r}")
        for name in ("reflect_angle", "normal_angle"):
            if not 0.0 <= getattr(self, name) <= math.pi / 2:
                raise ValueError(f"SimParams.{name} must be in [0, pi/2], got {getattr(self, name)!r}")

    @property
    def max_turn(self) -> float:
        """Largest rotation (rad) a slow collision applies in one control period."""
        return self.turn_rate * self.robot.control_period


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def drive(
    poses: np.ndarray,
    rates: np.ndarray,
    params: RobotParams,
    wheel_noise: np.ndarray | None = None,
    heading_noise: np.ndarray | None = None,
    speed_scale: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The poses after one control period at wheel ``rates`` (n, 2), ignoring walls, and
    the forward speeds (n,) m/s the wheels drove at (their mean; negative = backward).

    ``wheel_noise`` (n, 2) and ``heading_noise`` (n,) are standard normal draws (or
    None for a noiseless drive); they are scaled here by ``params.wheel_noise`` and
    ``params.heading_noise``. ``speed_scale`` (n, 2), if given, multiplies each wheel's
    speed before its noise (a per-trial wheel calibration, ``sim.robust``).
    """
    speeds = rates * params.full_speed
    if speed_scale is not None:
        speeds = speeds * speed_scale
    if wheel_noise is not None:
        speeds = speeds * (1.0 + params.wheel_noise * wheel_noise)
    out = wheel_kinematics(poses, speeds[:, 0], speeds[:, 1], params.control_period, params)
    if heading_noise is not None:
        moving = (rates[:, 0] != 0) | (rates[:, 1] != 0)
        out[:, 2] = wrap(out[:, 2] + params.heading_noise * heading_noise * moving)
    return out, 0.5 * (speeds[:, 0] + speeds[:, 1])


# ------------------------------------------------------------------ the compiled drive


def drive_constants(params: RobotParams) -> np.ndarray:
    """The constants ``drive_compiled`` reads, in its order."""
    return np.array([params.full_speed, params.wheel_noise, params.wheel_base, params.axle_offset,
                     params.control_period, params.heading_noise])


@njit(cache=True, nogil=True, error_model="numpy")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, nogil=True, error_model="numpy")
def drive_compiled(poses, motors, wheel, noisy, c, rates, out, sin_cos, forward, scale):
    """``quantise_motors(as_motor_array(motors))`` → ``rates`` (n, 2), then ``drive`` up to
    its final heading: ``out[:, :2]`` the new centre, ``sin_cos`` (2, n) the sine and
    cosine of the new heading (numpy's ``arctan2`` of them is ``out[:, 2]``) and
    ``forward`` (n,). ``wheel`` (n, 2) standard normals, read when ``noisy``; ``scale``
    (n, 2) each wheel's speed scale (ones: the plain drive; ``x * 1.0`` is exact)."""
    full_speed, wheel_noise, wheel_base, a, dt = c[0], c[1], c[2], c[3], c[4]
    for r in range(poses.shape[0]):
        left = 0.0
        right = 0.0
        for w in range(2):
            m = motors[r, w]
            if m != m:
                m = 0.0
            m = min(max(m, -1.0), 1.0)
            mag = 1.0 if abs(m) >= 0.75 else (0.5 if abs(m) >= 0.25 else 0.0)
            rate = math.copysign(mag, m) * (1.0 if mag > 0.0 else 0.0)
            rates[r, w] = rate
            v = rate * full_speed
            v = v * scale[r, w]
            if noisy:
                v = v * (1.0 + wheel_noise * wheel[r, w])
            if w == 0:
                left = v
            else:
                right = v
        x = poses[r, 0]
        y = poses[r, 1]
        th = poses[r, 2]
        v = 0.5 * (left + right)
        om = (right - left) / wheel_base
        ct = math.cos(th)
        st = math.sin(th)
        ax = x + a * ct
        ay = y + a * st
        dth = om * dt
        if abs(dth) < 1e-9:
            fwd = v * dt
            side = 0.5 * v * dt * dth
        else:
            fwd = v * dt * math.sin(dth) / dth
            side = v * dt * (1.0 - math.cos(dth)) / dth
        ax2 = ax + fwd * ct - side * st
        ay2 = ay + fwd * st + side * ct
        th2 = th + dth
        c2 = math.cos(th2)
        s2 = math.sin(th2)
        out[r, 0] = ax2 - a * c2
        out[r, 1] = ay2 - a * s2
        sin_cos[0, r] = s2
        sin_cos[1, r] = c2
        forward[r] = 0.5 * (left + right)


@njit(cache=True, nogil=True, error_model="numpy")
def turn_compiled(heading, rates, noise, heading_noise):
    """``drive``'s heading noise in place: a robot whose wheels turn gets
    ``heading_noise``·N(0, 1) (``noise`` (n,)), and every heading is wrapped."""
    for r in range(heading.shape[0]):
        moving = 1.0 if (rates[r, 0] != 0.0 or rates[r, 1] != 0.0) else 0.0
        heading[r] = _wrap(heading[r] + heading_noise * noise[r] * moving)
