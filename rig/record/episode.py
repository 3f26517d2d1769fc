"""Episodes as the experimenter sees them, and ``RecordingRig``, the wrapper that buffers them.

``RecordingRig`` wraps any ``Rig`` (a Gymnasium-style wrapper: the backends know nothing of
it). Each step it keeps copies of the small per-robot arrays (motors, eyes, touch, poses,
time) in Python lists; ``episodes()`` stacks them into one ``Episode`` per robot slot. The
evolution loop computes fitness from these buffers, so the step cost is a handful of array
copies (a few microseconds for a batch of 160 robots).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from rig.interface import (
    TOUCH_SENSORS,
    Observation,
    Optics,
    RigBase,
    RigError,
    RobotParams,
    ToytownError,
    wheel_kinematics,
)

log = logging.getLogger(__name__)


class RecordError(ToytownError):
    """An episode file that cannot be written or read; the message names the file."""


@dataclass
class EpisodeMeta:
    """What one episode was: who (generation, individual, trial), with which genotype and eyes."""

    episode_id: str                     # e.g. "g0003-i017-t2"
    generation: int
    individual: int
    trial: int
    seed: int
    genotype: str                       # the genotype's JSON text
    acceptance: float                   # α (0 for blind)
    directions: tuple[float, ...]       # receptor directions relative to heading (() for blind)
    network: dict | None                # decoded network for drawing (units, links)
    scene: dict                         # rig.scene.Scene.to_dict()
    task: str = "cylinder"
    robot_radius: float = 0.1
    fitness: float = float("nan")       # filled in at the end of the episode
    trial_score: float = float("nan")
    elevations: tuple[float, ...] = ()  # receptor axis elevations (() = all horizontal; rig.interface.Optics)
    acceptances: tuple[float, ...] = ()  # each receptor's own α (() = all ``acceptance``)

    def __post_init__(self) -> None:
        self.directions = tuple(float(d) for d in self.directions)
        self.elevations = tuple(float(e) for e in self.elevations)
        self.acceptances = tuple(float(a) for a in self.acceptances)

    @property
    def eccentricity(self) -> float:
        """β of the receptor layout (largest |direction|); 0 for blind robots."""
        return max((abs(d) for d in self.directions), default=0.0)


@dataclass
class Episode:
    """One robot's episode: T steps, T+1 observations (the reset's and each step's)."""

    meta: EpisodeMeta
    time: np.ndarray      # (T+1,) seconds
    poses: np.ndarray     # (T+1, 3) x, y, heading (experimenter's view)
    eyes: np.ndarray      # (T+1, k)
    touch: np.ndarray     # (T+1, 6)
    motors: np.ndarray    # (T, 2) motor signals in [-1,1] given to step()
    outputs: np.ndarray   # (T, 4) output-unit activity S1..S4 (NaN if not noted)
    images: list = field(default_factory=list)  # (time, uint8 panorama) per observation, gantry only

    @property
    def steps(self) -> int:
        return int(self.motors.shape[0])

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.time.size else 0.0

    @property
    def receptors(self) -> int:
        return int(self.eyes.shape[1])

    def pack(self) -> "PackedEpisode":
        """This episode with its arrays in the compact lossless encoding (``rig.record.codec``)."""
        return pack_episodes([self])[0]

    def check(self, where: str = "episode") -> None:
        """Raise ``RecordError`` unless the arrays have the shapes of one T-step episode."""
        t = self.motors.shape[0] if self.motors.ndim == 2 else -1
        want = {
            "time": (t + 1,), "poses": (t + 1, 3), "touch": (t + 1, len(TOUCH_SENSORS)),
            "motors": (t, 2), "outputs": (t, 4),
        }
        for name, shape in want.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise RecordError(f"{where} {self.meta.episode_id}: {name} has shape {got}, expected {shape}")
        if self.eyes.ndim != 2 or self.eyes.shape[0] != t + 1:
            raise RecordError(f"{where} {self.meta.episode_id}: eyes has shape {self.eyes.shape}, expected ({t + 1}, k)")


@dataclass
class PackedEpisode:
    """An episode whose arrays travel as the compact encoding (under a third of the float64 bytes):
    what a worker process ships back to be written; ``unpack`` gives the ``Episode`` again."""

    meta: EpisodeMeta
    steps: int
    receptors: int
    time: np.ndarray      # (T+1,) kept plain: the writer places the episode on the log timeline
    blob: bytes
    images: list = field(default_factory=list)

    def unpack(self) -> Episode:
        from rig.record.codec import decode

        d = decode(self.blob)
        return Episode(self.meta, d["time"], d["poses"], d["eyes"], d["touch"], d["motors"], d["outputs"],
                       list(self.images))


def pack_episodes(episodes: Sequence[Episode]) -> list[PackedEpisode]:
    """Each episode packed (encoded together: a few numpy calls per batch)."""
    from rig.record.codec import encode_many

    for e in episodes:
        e.check()
    return [PackedEpisode(e.meta, e.steps, e.receptors, np.asarray(e.time, dtype=float), b, list(e.images))
            for e, b in zip(episodes, encode_many(episodes))]


def unpack(episode) -> Episode:
    """An ``Episode`` from an Episode or a PackedEpisode."""
    return episode.unpack() if isinstance(episode, PackedEpisode) else episode


def default_meta(slot: int, scene=None, optics: Optics | None = None) -> EpisodeMeta:
    """A placeholder meta for a robot slot nobody described (``begin`` not called)."""
    return EpisodeMeta(
        episode_id=f"r{slot:03d}", generation=0, individual=slot, trial=0, seed=0, genotype="",
        acceptance=optics.acceptance if optics and optics.count else 0.0,
        directions=optics.directions if optics else (), network=None,
        scene=scene.to_dict() if hasattr(scene, "to_dict") else {},
        elevations=optics.elevations if optics else (), acceptances=optics.acceptances if optics else (),
    )


class RecordingRig(RigBase):
    """Wraps any Rig; buffers every step of the batch of episodes under way.

    Call ``begin(metas)`` (one meta per robot slot) before each ``reset``; ``note_activity``
    before a ``step`` stores the output units' activity that produced its motor signals.
    """

    def __init__(self, rig) -> None:
        self.rig = rig
        self.robots: int = rig.robots
        self._pending: list[EpisodeMeta] | None = None
        self._metas: list[EpisodeMeta] = []
        self._counts: np.ndarray = np.zeros(self.robots, dtype=int)
        self._clear()
        self._closed = False

    def _clear(self) -> None:
        self._time: list[float] = []
        self._poses: list[np.ndarray] = []
        self._eyes: list[np.ndarray] = []
        self._touch: list[np.ndarray] = []
        self._motors: list[np.ndarray] = []
        self._outputs: list[np.ndarray] = []
        self._images: list[tuple[float, np.ndarray]] = []
        self._activity: np.ndarray | None = None
        self._nan_outputs = np.full((self.robots, 4), np.nan)

    # ----------------------------------------------------------------- the Rig protocol

    def begin(self, metas: Sequence[EpisodeMeta]) -> None:
        """Describe the episodes the next ``reset`` starts: one meta per robot slot."""
        metas = list(metas)
        if len(metas) != self.robots:
            raise ValueError(f"begin: got {len(metas)} episode metas for {self.robots} robots")
        self._pending = metas

    def reset(self, scene, optics, poses, *, seed=None) -> Observation:
        obs = self.rig.reset(scene, optics, poses, seed=seed)
        per_robot = [optics] * self.robots if isinstance(optics, Optics) else list(optics)
        self._counts = np.array([o.count for o in per_robot], dtype=int)
        if self._pending is not None:
            self._metas, self._pending = self._pending, None
        else:
            self._metas = [default_meta(i, scene, per_robot[i]) for i in range(self.robots)]
        if hasattr(scene, "to_dict"):
            for m in self._metas:
                if not m.scene:
                    m.scene = scene.to_dict()
        self._clear()
        self._record(obs)
        return obs

    def note_activity(self, outputs: np.ndarray) -> None:
        """The output units' activity S1..S4 (robots, 4) behind the next step's motors."""
        self._activity = np.array(outputs, dtype=float)

    def step(self, motors) -> Observation:
        if not self._time:
            raise RigError("RecordingRig.step called before reset")
        self._motors.append(np.array(motors, dtype=float))
        a, self._activity = self._activity, None
        self._outputs.append(self._nan_outputs if a is None else a)
        obs = self.rig.step(motors)
        self._record(obs)
        return obs

    def _record(self, obs: Observation) -> None:
        pano = getattr(self.rig, "panorama", None)  # a camera backend's view (one robot: the gantry)
        if pano is not None and self.robots == 1:
            self._images.append((float(obs.time), np.clip(pano, 0, 255).astype(np.uint8)))
        self._time.append(float(obs.time))
        self._poses.append(np.array(self.rig.poses(), dtype=float))
        self._eyes.append(np.array(obs.eyes, dtype=float))
        self._touch.append(np.array(obs.touch, dtype=float))

    def poses(self) -> np.ndarray:
        return self._poses[-1].copy() if self._poses else self.rig.poses()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.rig.close()

    # ----------------------------------------------------------------- the buffers

    def episodes(self) -> list[Episode]:
        """The batch so far, one Episode per robot slot (fresh arrays, not the buffers)."""
        if not self._time:
            return []
        n = self.robots
        time = np.asarray(self._time, dtype=float)
        poses = np.stack(self._poses, axis=1)           # (robots, T+1, 3)
        eyes = np.stack(self._eyes, axis=1)             # (robots, T+1, kmax)
        touch = np.stack(self._touch, axis=1)
        if self._motors:
            motors = np.stack(self._motors, axis=1)     # (robots, T, 2)
            outputs = np.stack(self._outputs, axis=1)
        else:
            motors, outputs = np.zeros((n, 0, 2)), np.zeros((n, 0, 4))
        out = []
        for i in range(n):
            k = min(int(self._counts[i]), eyes.shape[2])
            out.append(Episode(self._metas[i], time.copy(), poses[i], eyes[i, :, :k], touch[i], motors[i], outputs[i],
                               list(self._images) if n == 1 else []))
        return out


def synthetic_episode(meta: EpisodeMeta, steps: int, rng: np.random.Generator,
                      params: RobotParams = RobotParams(), arena_radius: float = 1.0) -> Episode:
    """A plausible episode without the sim (for tests, benchmarks and demos).

    The robot drives the paper's five motor rates, changing them now and then, by the shared
    wheel kinematics, kept inside a circular arena; eyes see brightness falling towards the wall.
    """
    k = len(meta.directions)
    motors = np.empty((steps, 2))
    m = rng.choice([-1.0, -0.5, 0.5, 1.0], size=2)
    for t in range(steps):
        if rng.random() < 0.05:
            m = rng.choice([-1.0, -0.5, 0.0, 0.5, 1.0], size=2)
        motors[t] = m
    poses = np.empty((steps + 1, 3))
    r0 = rng.uniform(0, 0.6 * arena_radius)
    a0 = rng.uniform(-math.pi, math.pi)
    poses[0] = (r0 * math.cos(a0), r0 * math.sin(a0), rng.uniform(-math.pi, math.pi))
    touch = np.zeros((steps + 1, len(TOUCH_SENSORS)))
    lim = arena_radius - params.radius
    for t in range(steps):
        speed = motors[t] * params.full_speed
        nxt = wheel_kinematics(poses[t : t + 1], speed[:1], speed[1:], params.control_period, params)[0]
        d = math.hypot(nxt[0], nxt[1])
        if d > lim:  # slide along the wall and feel it
            nxt[0] *= lim / d
            nxt[1] *= lim / d
            touch[t + 1, 0 if motors[t].sum() >= 0 else 1] = 1.0
        poses[t + 1] = nxt
    dist = np.hypot(poses[:, 0], poses[:, 1]) / arena_radius
    eyes = np.empty((steps + 1, k))
    for j, d in enumerate(meta.directions):
        facing = np.cos(poses[:, 2] + d - np.arctan2(poses[:, 1], poses[:, 0]))
        raw = 0.8 - 0.6 * dist * np.clip(facing, 0, 1) + rng.normal(0, 0.02, steps + 1)
        eyes[:, j] = np.round(np.clip(raw, 0, 1) * 31) / 31
    outputs = np.clip(np.stack([motors[:, 0], -motors[:, 0], motors[:, 1], -motors[:, 1]], 1), 0, 1)
    outputs = outputs + rng.uniform(0, 0.05, outputs.shape)
    time = np.arange(steps + 1) * params.control_period
    return Episode(meta, time, poses, eyes, touch, motors, outputs)
