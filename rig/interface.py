"""The Rig contract and the types every backend shares (docs/design.md, "The Rig contract").

A backend drives ``robots`` robots at once. The loop every user writes::

    with make_rig(...) as rig:
        obs = rig.reset(scene, optics, poses, seed=7)
        for _ in range(steps):
            motors = controller.step(obs)        # (robots, 2) in [-1, 1]
            obs = rig.step(motors)
        truth = rig.poses()                      # the experimenter's view, never a sensor

Units: metres, seconds, radians; world frame z up, heading 0 along +x, angles
counter-clockwise (so a receptor at +beta looks to the robot's left).

This module also holds what both backends must agree on so that one genotype means the
same robot on both: the five motor rates and their quantisation rule, the robot's body
(``RobotParams``) with its wheel kinematics, and the ray grid of a receptor's field.
It imports nothing of the project.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

# ---------------------------------------------------------------------------- touch

TOUCH_SENSORS: tuple[str, ...] = (
    "front_bumper",
    "back_bumper",
    "front_left_whisker",
    "front_right_whisker",
    "back_left_whisker",
    "back_right_whisker",
)
"""The fixed order of ``Observation.touch`` columns."""

# ---------------------------------------------------------------------------- motors

MOTOR_RATES: np.ndarray = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
"""The paper's five wheel rates as fractions of full speed: full and half backward,
stationary, half and full forward (paper §3.2.2)."""

MOTOR_THRESHOLDS: np.ndarray = np.array([-0.75, -0.25, 0.25, 0.75])
"""Boundaries between the rates: a signal s maps to the rate nearest to it, that is
|s| < 0.25 → stop, 0.25 ≤ |s| < 0.75 → half, |s| ≥ 0.75 → full, sign kept."""


def quantise_motors(signals: np.ndarray) -> np.ndarray:
    """Map motor signals in [-1, 1] to the five wheel rates (the one rule every rig uses).

    Values outside [-1, 1] (or NaN) never reach the wheels: NaN means stop, the rest
    is clipped first. Ties at a boundary go to the faster rate.
    """
    s = np.nan_to_num(np.asarray(signals, dtype=float), nan=0.0)
    s = np.clip(s, -1.0, 1.0)
    mag = np.where(np.abs(s) >= 0.75, 1.0, np.where(np.abs(s) >= 0.25, 0.5, 0.0))
    return np.copysign(mag, s) * (mag > 0)


# ---------------------------------------------------------------------------- poses

POSITION_QUANTUM = 2.0 ** -16
"""m: the pose lattice's step in x and y (about 15 µm; ``sim.lattice``, ``rig.record.codec``)."""
HEADING_QUANTUM = math.pi / 8192
"""rad: the pose lattice's step in heading (2π / 2^14, about 0.022°): a full-speed step (20 mm)
turned by it moves the body about 7.7 µm, half a ``POSITION_QUANTUM``."""


# ---------------------------------------------------------------------------- body


@dataclass(frozen=True)
class RobotParams:
    """The simulated robot's body and drive: every physical constant of the robot.

    Defaults are plausible for the Sussex robot of the paper (a cylinder about 20 cm
    across, two front drive wheels and a trailing castor): they are the project's
    stated choice, not values given in the paper.
    """

    radius: float = 0.10            # m, body radius (arrow length in the figures = 2 × this)
    wheel_base: float = 0.16        # m, distance between the two drive wheels
    axle_offset: float = 0.04       # m, wheel axle ahead of the body centre (castor trails)
    full_speed: float = 0.20        # m/s, wheel surface speed at rate ±1
    control_period: float = 0.10    # s, one Rig.step
    eye_height: float = 0.15        # m, photoreceptor height above the floor
    whisker_reach: float = 0.05     # m, beyond the body, where a whisker feels a wall
    whisker_angle: float = math.radians(40)  # off the long axis, front and back pairs
    wheel_noise: float = 0.05       # relative s.d. of each wheel's speed per step
    heading_noise: float = 0.01     # rad s.d. added to heading per step
    receptor_noise: float = 0.02    # s.d. of additive noise on a receptor value
    brightness_levels: int = 32     # a receptor reports one of this many levels in [0, 1]

    def __post_init__(self) -> None:
        for name in ("radius", "wheel_base", "full_speed", "control_period", "eye_height"):
            if not getattr(self, name) > 0:
                raise ValueError(f"RobotParams.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("axle_offset", "whisker_reach", "wheel_noise", "heading_noise", "receptor_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"RobotParams.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.brightness_levels < 2:
            raise ValueError("RobotParams.brightness_levels must be at least 2")
        if self.wheel_base / 2 > self.radius:
            raise ValueError("RobotParams: the wheels must lie inside the body")


def wheel_kinematics(
    poses: np.ndarray, left: np.ndarray, right: np.ndarray, dt: float, params: RobotParams
) -> np.ndarray:
    """Exact arc motion of a differential drive for one period (no noise, no walls).

    ``poses`` (n, 3) are body-centre poses; ``left``/``right`` (n,) are wheel surface
    speeds in m/s. The robot turns about the midpoint of its axle, which sits
    ``axle_offset`` ahead of the body centre, so turning on the spot swings the
    centre round that point, as on the real robot with a trailing castor.
    """
    x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
    v = 0.5 * (left + right)
    w = (right - left) / params.wheel_base
    a = params.axle_offset
    ax = x + a * np.cos(th)
    ay = y + a * np.sin(th)
    dth = w * dt
    small = np.abs(dth) < 1e-9
    safe = np.where(small, 1.0, dth)
    # displacement of the axle midpoint along the arc
    fwd = np.where(small, v * dt, v * dt * np.sin(safe) / safe)
    side = np.where(small, 0.5 * v * dt * dth, v * dt * (1.0 - np.cos(safe)) / safe)
    ax2 = ax + fwd * np.cos(th) - side * np.sin(th)
    ay2 = ay + fwd * np.sin(th) + side * np.cos(th)
    th2 = th + dth
    out = np.empty_like(poses, dtype=float)
    out[:, 0] = ax2 - a * np.cos(th2)
    out[:, 1] = ay2 - a * np.sin(th2)
    out[:, 2] = np.arctan2(np.sin(th2), np.cos(th2))
    return out


# ---------------------------------------------------------------------------- optics


@dataclass(frozen=True)
class Optics:
    """One robot's eyes: k receptors sharing an acceptance angle, each with a direction.

    ``directions`` are azimuths relative to the heading (counter-clockwise, so the
    paper's pair is (+beta, -beta): left eye, right eye). Each receptor's field is a
    square ``acceptance`` wide in azimuth and elevation around its axis, sampled on a
    ``grid`` × ``grid`` regular grid of rays.

    ``elevations`` tilt each receptor's axis up (positive) or down from the horizontal,
    one per direction, in radians (|e| < π/4): a receptor placed anywhere on the
    panorama, as the gantry's virtual receptors are (Harvey, Husbands & Cliff 1994).
    Empty means every axis is horizontal, the paper's eyes; all-zero elevations are
    stored as empty, so the two are one phenotype.

    ``acceptances`` give each receptor its own field width, one per direction, each in
    (0, π], as the gantry's evolved receptive fields each had their own size; empty means
    every receptor is ``acceptance`` wide. Given, ``acceptance`` is their widest (what a
    one-number summary such as ``fitness.csv``'s ``best_acceptance`` reports), and widths
    all equal to ``acceptance`` are stored as empty.
    """

    acceptance: float = math.pi / 2
    directions: tuple[float, ...] = ()
    grid: int = 4
    elevations: tuple[float, ...] = ()
    acceptances: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "directions", tuple(float(d) for d in self.directions))
        el = tuple(float(e) for e in self.elevations)
        if el and len(el) != len(self.directions):
            raise ValueError(f"got {len(el)} elevations for {len(self.directions)} receptors")
        if any(not abs(e) < math.pi / 4 for e in el):
            raise ValueError(f"receptor elevations must lie in (-pi/4, pi/4), got {el}")
        object.__setattr__(self, "elevations", el if any(e != 0.0 for e in el) else ())
        acc = tuple(float(a) for a in self.acceptances)
        if acc and len(acc) != len(self.directions):
            raise ValueError(f"got {len(acc)} acceptance angles for {len(self.directions)} receptors")
        if any(not 0.0 < a <= math.pi + 1e-12 for a in acc):
            raise ValueError(f"acceptance angles must be in (0, pi], got {acc}")
        if acc:
            object.__setattr__(self, "acceptance", max(acc))
        object.__setattr__(self, "acceptances", acc if any(a != self.acceptance for a in acc) else ())
        if not (0.0 < self.acceptance <= math.pi + 1e-12):
            raise ValueError(f"acceptance angle must be in (0, pi], got {self.acceptance}")
        if self.grid < 1:
            raise ValueError(f"ray grid must be at least 1, got {self.grid}")

    @classmethod
    def paired(cls, acceptance: float, eccentricity: float, grid: int = 4) -> "Optics":
        """The paper's bilaterally symmetric pair at ±eccentricity (β)."""
        return cls(acceptance, (eccentricity, -eccentricity), grid)

    @classmethod
    def blind(cls) -> "Optics":
        return cls(math.pi / 2, (), 4)

    @property
    def count(self) -> int:
        return len(self.directions)

    def acceptance_array(self) -> np.ndarray:
        """Each receptor's acceptance angle (k,)."""
        return np.asarray(self.acceptances, dtype=float) if self.acceptances else np.full(self.count, self.acceptance)

    def elevation_array(self) -> np.ndarray:
        """The receptors' axis elevations (k,), zeros for horizontal eyes."""
        return np.asarray(self.elevations, dtype=float) if self.elevations else np.zeros(self.count)

    @property
    def eccentricity(self) -> float:
        """β of a paired layout (the largest |direction|); 0 for blind robots."""
        return max((abs(d) for d in self.directions), default=0.0)

    def ray_offsets(self) -> np.ndarray:
        """Angular offsets of the grid along one side: (i + ½)/g·α − α/2."""
        return ray_offsets(self.acceptance, self.grid)

    def ray_angles(self) -> tuple[np.ndarray, np.ndarray]:
        """Azimuth (relative to heading) and elevation of every ray: two (k, g*g) arrays."""
        d = np.asarray(self.directions, dtype=float).reshape(-1, 1)
        k, g = len(d), self.grid
        off = ray_offsets(self.acceptance_array(), g)                         # (k, g), each receptor's own
        az = d + np.broadcast_to(off[:, None, :], (k, g, g)).reshape(k, -1)    # azimuth offset along a row
        el = np.broadcast_to(off[:, :, None], (k, g, g)).reshape(k, -1).copy()  # elevation offset down a column
        if self.elevations:
            el = tilt(el, self.elevation_array().reshape(-1, 1))
        return az, el


STEEPEST_RAY = math.pi / 2 - 1e-9
"""The steepest a ray may look up or down. A tilted receptor (``Optics.elevations``) with a
wide field has rays past the vertical; each backend reads such a ray as this steep one
(straight up or down, the ceiling or the floor at the robot's feet)."""


def tilt(offsets: np.ndarray, elevations) -> np.ndarray:
    """Ray elevations: grid ``offsets`` about axes tilted by ``elevations`` (broadcast),
    clipped to ±``STEEPEST_RAY``."""
    return np.clip(np.asarray(offsets, dtype=float) + elevations, -STEEPEST_RAY, STEEPEST_RAY)


def ray_offsets(acceptance: np.ndarray | float, grid: int) -> np.ndarray:
    """Offsets (i + ½)/g·α − α/2 for i in 0..g-1; broadcasts over an array of α."""
    i = (np.arange(grid) + 0.5) / grid
    a = np.asarray(acceptance, dtype=float)[..., None]
    return i * a - a / 2


def stack_optics(optics: "Optics | Sequence[Optics]", robots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-robot optics as arrays: acceptance (n,), directions (n, kmax), mask (n, kmax).

    Robots with fewer than kmax receptors have their unused columns masked out; a
    backend reports 0 there. All robots in one batch share the ray grid size.
    """
    if isinstance(optics, Optics):
        optics = [optics] * robots
    optics = list(optics)
    if len(optics) != robots:
        raise ValueError(f"got optics for {len(optics)} robots, expected {robots}")
    grids = {o.grid for o in optics}
    if len(grids) > 1:
        raise ValueError(f"all robots in a batch must share a ray grid, got {sorted(grids)}")
    kmax = max((o.count for o in optics), default=0)
    acc = np.array([o.acceptance for o in optics], dtype=float)
    dirs = np.zeros((robots, kmax))
    mask = np.zeros((robots, kmax), dtype=bool)
    for i, o in enumerate(optics):
        dirs[i, : o.count] = o.directions
        mask[i, : o.count] = True
    return acc, dirs, mask


def _per_receptor(optics: "Optics | Sequence[Optics]", robots: int, given: str, values: str, fill: float):
    """(n, kmax) of each robot's ``values()`` (``fill`` in unused columns), or None when no
    robot's ``given`` tuple is set."""
    if isinstance(optics, Optics):
        optics = [optics] * robots
    optics = list(optics)
    if not any(getattr(o, given) for o in optics):
        return None
    kmax = max((o.count for o in optics), default=0)
    out = np.full((len(optics), kmax), fill)
    for i, o in enumerate(optics):
        out[i, : o.count] = getattr(o, values)()
    return out


def stack_acceptances(optics: "Optics | Sequence[Optics]", robots: int) -> np.ndarray | None:
    """Per-robot, per-receptor acceptance angles (n, kmax), or None when every robot's
    receptors share one angle (``stack_optics``' ``acceptance`` column then says it all)."""
    return _per_receptor(optics, robots, "acceptances", "acceptance_array", math.pi / 2)


def stack_elevations(optics: "Optics | Sequence[Optics]", robots: int) -> np.ndarray | None:
    """Per-robot receptor elevations (n, kmax) beside ``stack_optics``' arrays, or None
    when every receptor in the batch looks horizontally (the backends' fast path)."""
    return _per_receptor(optics, robots, "elevations", "elevation_array", 0.0)


# ---------------------------------------------------------------------------- observation


@dataclass(frozen=True)
class Observation:
    """What the robots sense after a reset or step, nothing more.

    ``eyes`` (robots, k) brightness in [0, 1] (k = the largest receptor count in the
    batch; 0 in the unused columns of robots with fewer); ``touch`` (robots, 6) in [0, 1]
    in the order of ``TOUCH_SENSORS``; ``time`` in seconds since the reset.
    """

    eyes: np.ndarray
    touch: np.ndarray
    time: float = 0.0

    @property
    def robots(self) -> int:
        return self.touch.shape[0]


# ---------------------------------------------------------------------------- the protocol


class ToytownError(Exception):
    """Base of every error a user can cause (bad file, bad flag, no device): the CLI
    prints its message as one line and exits non-zero, without a traceback."""


class RigError(ToytownError, RuntimeError):
    """A backend failure the user must see in one line (device, calibration, timeout)."""


@runtime_checkable
class Rig(Protocol):
    """A world of ``robots`` robots, simulated or real (docs/design.md).

    ``reset(seed=...)`` takes one int or one seed per robot (see ``robot_keys``): a
    backend draws each robot's noise from that robot's own stream, so an episode's
    outcome does not depend on the other episodes in its batch.
    """

    robots: int

    def reset(self, scene, optics, poses: np.ndarray, *, seed=None) -> Observation: ...

    def step(self, motors: np.ndarray) -> Observation: ...

    def poses(self) -> np.ndarray: ...

    def close(self) -> None: ...


class RigBase:
    """Mixin giving every backend context-manager closing (close must be idempotent)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError


def as_motor_array(motors: np.ndarray, robots: int) -> np.ndarray:
    """Validate a step's motor array: shape (robots, 2), finite values clipped to [-1, 1]."""
    m = np.asarray(motors, dtype=float)
    if m.shape != (robots, 2):
        raise ValueError(f"motors must have shape ({robots}, 2), got {m.shape}")
    return np.clip(np.nan_to_num(m, nan=0.0), -1.0, 1.0)


# ---------------------------------------------------------------------------- noise streams

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def splitmix64(x: np.ndarray) -> np.ndarray:
    """The splitmix64 finaliser on uint64 arrays (wrapping arithmetic)."""
    z = np.asarray(x, dtype=np.uint64) + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def stream_uniforms(keys: np.ndarray, counter: int, count: int) -> np.ndarray:
    """Uniforms in [0, 1) from per-robot counter-based streams: (len(keys), count).

    Robot i's numbers depend only on its key, the counter and the draw's index, never
    on which other robots share the batch or how many draws the call makes — so an
    episode's noise is the same whether it runs alone, in a batch of 160, or on another
    machine. Draw j of call c is splitmix64(splitmix64(key + c·φ) + (j + 1)·φ), φ the
    64-bit golden ratio; the numba kernels of the controller use the same formula.
    """
    keys = np.asarray(keys, dtype=np.uint64).reshape(-1, 1)
    with np.errstate(over="ignore"):
        call = splitmix64(keys + np.uint64(counter) * _GOLDEN)
        h = splitmix64(call + np.arange(1, count + 1, dtype=np.uint64) * _GOLDEN)
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


class NoiseStreams:
    """A batch's per-robot noise streams with the ``Generator.standard_normal`` call
    shape the backends use: each call is one counter step of every robot's stream."""

    def __init__(self, keys: np.ndarray):
        self.keys = np.asarray(keys, dtype=np.uint64)
        self.counter = 0

    def standard_normal(self, shape) -> np.ndarray:
        shape = (shape,) if np.ndim(shape) == 0 else tuple(shape)
        if shape[0] != len(self.keys):
            raise ValueError(f"noise for {shape[0]} robots asked of {len(self.keys)} streams")
        count = int(np.prod(shape[1:], dtype=int))
        z = stream_normals(self.keys, self.counter, count)
        self.counter += 1
        return z.reshape(shape)


def stream_normals(keys: np.ndarray, counter: int, count: int) -> np.ndarray:
    """Standard normals from the per-robot streams (Box–Muller on ``stream_uniforms``)."""
    pairs = (count + 1) // 2
    u = stream_uniforms(keys, counter, 2 * pairs)
    r = np.sqrt(-2.0 * np.log1p(-u[:, 0::2]))
    a = 2.0 * np.pi * u[:, 1::2]
    z = np.empty((u.shape[0], 2 * pairs))
    z[:, 0::2] = r * np.cos(a)
    z[:, 1::2] = r * np.sin(a)
    return z[:, :count]


def stream_normals_calls(keys: np.ndarray, counters: np.ndarray, count: int) -> np.ndarray:
    """``stream_normals`` for several calls at once, (len(keys), len(counters), count):
    element [i, c] is bit for bit ``stream_normals(keys, counters[c], count)[i]``, so a
    backend can draw many steps' noise in one go (the same operations, element by element)."""
    keys = np.asarray(keys, dtype=np.uint64).reshape(-1, 1, 1)
    ctr = np.asarray(counters, dtype=np.uint64).reshape(1, -1, 1)
    pairs = (count + 1) // 2
    with np.errstate(over="ignore"):
        call = splitmix64(keys + ctr * _GOLDEN)
        h = splitmix64(call + np.arange(1, 2 * pairs + 1, dtype=np.uint64) * _GOLDEN)
    u = (h >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
    r = np.sqrt(-2.0 * np.log1p(-u[..., 0::2]))
    a = 2.0 * np.pi * u[..., 1::2]
    z = np.empty(u.shape)
    z[..., 0::2] = r * np.cos(a)
    z[..., 1::2] = r * np.sin(a)
    return z[..., :count]


def robot_keys(seed: "int | Sequence[int] | np.ndarray | None", robots: int) -> np.ndarray:
    """Per-robot stream keys from a reset seed: one int (robot i gets stream i of it),
    or one seed per robot (what the evolution loop passes, so episodes are independent
    of batching). ``None`` draws fresh entropy."""
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0])
    if np.ndim(seed) == 0:
        base = np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0]
        with np.errstate(over="ignore"):
            return splitmix64(np.uint64(base) + np.arange(robots, dtype=np.uint64) * _GOLDEN)
    s = np.asarray(seed).astype(np.uint64).reshape(-1)
    if s.shape[0] != robots:
        raise ValueError(f"got {s.shape[0]} seeds for {robots} robots")
    return splitmix64(s)
