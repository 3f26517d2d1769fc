"""The panel that checks a task's score means the task: degenerate controllers that must
score below its level, and a scripted, pose-aware controller that must score well above.

The controllers are experimenter-side scripts steering by the true pose (they exist only
to test scores, never as robots). Each is vectorised over robots: ``policy(poses, t,
state)`` takes the (n, 3) poses at scene time ``t`` (s) and a per-run ``state`` dict and
returns (n, 2) motor signals. The degenerate ones are the cheap attractors evolution
finds first (stand still, spin, one-wheel spin, drive straight, a wide arc, follow the
wall, random wheel signals); a score they can win rewards the wrong thing.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from evolution.arena import solid_clearance
from rig.interface import Optics, RobotParams
from rig.scene import Scene

ROBOT = RobotParams()
Policy = Callable[[np.ndarray, float, dict], np.ndarray]


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _const(left: float, right: float) -> Policy:
    return lambda p, t, s: np.tile([left, right], (len(p), 1)).astype(float)


def _random(seed: int = 0) -> Policy:
    def policy(p, t, s):
        rng = s.setdefault("rng", np.random.default_rng(seed))
        return rng.uniform(-1.0, 1.0, (len(p), 2))
    return policy


def _clearance(scene: Scene, x: np.ndarray, y: np.ndarray, t: float) -> np.ndarray:
    return solid_clearance(scene, x[:, None], y[:, None], np.array([t]))[:, 0]


def wall_follow(scene: Scene) -> Policy:
    """Keep the nearest wall or object on the right at about 5 cm, turning left when blocked."""
    r = ROBOT.radius

    def policy(p, t, s):
        ahead = _clearance(scene, *_probe(p, 0.16, 0.0), t)
        right = _clearance(scene, *_probe(p, 0.12, -math.pi / 2), t)
        out = np.tile([1.0, 1.0], (len(p), 1))
        out[right > r + 0.08] = (1.0, 0.5)
        out[right < r + 0.02] = (0.5, 1.0)
        out[ahead < r + 0.03] = (-1.0, 1.0)
        return out
    return policy


def _probe(p: np.ndarray, reach: float, angle: float):
    a = p[:, 2] + angle
    return p[:, 0] + reach * np.cos(a), p[:, 1] + reach * np.sin(a)


def degenerate_panel(scene: Scene) -> dict[str, Policy]:
    """The degenerate controllers every task's level must stand above."""
    return {
        "still": _const(0.0, 0.0),
        "spin": _const(1.0, -1.0),
        "one-wheel": _const(1.0, 0.0),
        "straight": _const(1.0, 1.0),
        "arc": _const(1.0, 0.5),
        "wall-follow": wall_follow(scene),
        "random": _random(0),
    }


# ------------------------------------------------------------ scripted controllers

def steer(p: np.ndarray, target: np.ndarray, fast: float = 1.0) -> np.ndarray:
    """Motors driving each robot towards its target (n, 2), turning on the spot when far off."""
    e = wrap(np.arctan2(target[:, 1] - p[:, 1], target[:, 0] - p[:, 0]) - p[:, 2])
    out = np.tile([fast, fast], (len(p), 1))
    out[e < -0.15] = (fast, 0.5 * fast)
    out[e > 0.15] = (0.5 * fast, fast)
    out[e > 0.6] = (-1.0, 1.0)
    out[e < -0.6] = (1.0, -1.0)
    return out


def _avoid_then(scene: Scene, inner: Policy) -> Policy:
    """``inner``'s motors, but turn on the spot while something is close ahead."""
    r = ROBOT.radius

    def policy(p, t, s):
        out = inner(p, t, s)
        ahead = _clearance(scene, *_probe(p, 0.18, 0.0), t)
        out[ahead < r + 0.03] = (1.0, -1.0)
        return out
    return policy


def shuttle(a, b, reach: float = 0.12, scene: Scene | None = None) -> Policy:
    """Drive to a, then b, then a, ... (each robot keeps its own goal)."""
    a, b = np.asarray(a, float), np.asarray(b, float)

    def policy(p, t, s):
        goal = s.setdefault("goal", np.hypot(*(p[:, :2] - a).T) <= np.hypot(*(p[:, :2] - b).T))  # True: going to b
        target = np.where(goal[:, None], b, a)
        arrived = np.hypot(*(p[:, :2] - target).T) < reach
        s["goal"] = np.where(arrived, ~goal, goal)
        return steer(p, np.where(s["goal"][:, None], b, a))
    return _avoid_then(scene, policy) if scene is not None else policy


def go_to(target_of: Callable[[float, dict], np.ndarray], stop: float = 0.05, fast: float = 1.0) -> Policy:
    """Steer to a (possibly moving, per-robot) point and stop within ``stop`` of it."""
    def policy(p, t, s):
        tgt = np.broadcast_to(target_of(t, s), (len(p), 2))
        out = steer(p, tgt, fast)
        out[np.hypot(*(p[:, :2] - tgt).T) < stop] = (0.0, 0.0)
        return out
    return policy


def run_policy(task, policy: Policy, seeds, steps: int = 300, backend: str = "numba",
               paired: bool = True) -> np.ndarray:
    """Trial scores (len(seeds),) of a pose-aware policy on ``task``, one trial per seed
    (trial k of a fitness sample of four: k mod 4), from the task's own start poses and
    swaps, paired as a run pairs them (``Task.trial_starts``; blind robots: the score reads
    poses only)."""
    from sim import SimRig

    scene = task.scene
    seeds = list(seeds)
    n = len(seeds)
    rig = SimRig(n, backend=backend)
    poses0, noise = task.trial_starts(seeds, scene, ROBOT, paired)
    rig.reset(scene, Optics.blind(), poses0, seed=noise)
    state: dict = {"scene": scene, "seeds": seeds}
    traj = [rig.poses()]
    for k in range(steps):
        rig.step(policy(rig.poses(), k * ROBOT.control_period, state))
        traj.append(rig.poses())
    poses = np.stack(traj, axis=1)
    return np.asarray(task.score(poses, np.zeros((n, steps + 1, 0)), scene), dtype=float)


def worst_of(scores: np.ndarray, trials: int) -> np.ndarray:
    """Fitness samples: the worst of each consecutive group of ``trials`` trial scores."""
    return scores[: len(scores) // trials * trials].reshape(-1, trials).min(axis=1)


def panel(task, *, seeds, steps: int = 300, trials: int = 4) -> dict[str, np.ndarray]:
    """Fitness samples (worst of ``trials``) of every degenerate controller and of the
    scripted one ("scripted"), each over the same start seeds."""
    from evolution.scripted import scripted

    out = {name: worst_of(run_policy(task, pol, seeds, steps), trials)
           for name, pol in degenerate_panel(task.scene).items()}
    out["scripted"] = worst_of(run_policy(task, scripted(task), seeds, steps), trials)
    return out


# ------------------------------------------------------------ a pose-aware navigator

class Navigator:
    """Shortest free paths over a grid of the scene's floor (cells ``cell`` m, free where
    a body of the robot's radius plus ``margin`` fits), for scripted controllers that
    must get round walls and objects: ``policy`` steers down the path-distance field."""

    def __init__(self, scene: Scene, cell: float = 0.05, margin: float = 0.03):
        a = scene.arena
        hw = a.radius if a.shape == "circle" else a.width / 2
        hd = a.radius if a.shape == "circle" else a.depth / 2
        self.x0, self.y0, self.cell = -hw, -hd, cell
        self.nx, self.ny = int(math.ceil(2 * hw / cell)), int(math.ceil(2 * hd / cell))
        gx, gy = np.meshgrid(self.x0 + (np.arange(self.nx) + 0.5) * cell, self.y0 + (np.arange(self.ny) + 0.5) * cell,
                             indexing="ij")
        self.centres = np.stack([gx.ravel(), gy.ravel()], axis=1)
        self.free = solid_clearance(scene, gx.ravel(), gy.ravel()) > ROBOT.radius + margin
        self._fields: dict = {}

    def index(self, x, y) -> np.ndarray:
        ix = np.clip(np.floor((np.asarray(x) - self.x0) / self.cell).astype(int), 0, self.nx - 1)
        iy = np.clip(np.floor((np.asarray(y) - self.y0) / self.cell).astype(int), 0, self.ny - 1)
        return ix * self.ny + iy

    def field(self, goals: np.ndarray) -> np.ndarray:
        """Path distance of every cell to the nearest of ``goals`` (k, 2) (inf where cut off)."""
        cells = np.unique(self.index(goals[:, 0], goals[:, 1]))
        key = cells.tobytes()
        if key not in self._fields:
            if len(self._fields) > 256:
                self._fields.clear()
            self._fields[key] = self._relax(cells)
        return self._fields[key]

    def _relax(self, cells: np.ndarray) -> np.ndarray:
        """Path distances over free cells (8-connected) from ``cells``, by repeated relaxation."""
        free = self.free.reshape(self.nx, self.ny)
        d = np.full((self.nx + 2, self.ny + 2), np.inf)
        inner = d[1:-1, 1:-1]
        inner.reshape(-1)[cells] = 0.0
        steps = [(dx, dy, math.hypot(dx, dy) * self.cell) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
        while True:
            best = inner.copy()
            for dx, dy, w in steps:
                np.minimum(best, d[1 + dx: self.nx + 1 + dx, 1 + dy: self.ny + 1 + dy] + w, out=best)
            best[~free] = np.inf
            best.reshape(-1)[cells] = 0.0
            if np.array_equal(best, inner):
                return best.ravel().copy()
            inner[...] = best

    def steer_down(self, p: np.ndarray, field: np.ndarray, fast: float = 1.0) -> np.ndarray:
        """Motors (n, 2) heading each robot to the lowest point of ``field`` a step ahead."""
        ang = p[:, 2:3] + np.linspace(-math.pi, math.pi, 16, endpoint=False)[None, :]
        x = p[:, :1] + 0.1 * np.cos(ang)
        y = p[:, 1:2] + 0.1 * np.sin(ang)
        v = field[self.index(x, y)]
        best = np.argmin(v, axis=1)
        k = np.arange(len(p))
        tgt = np.stack([x[k, best], y[k, best]], axis=1)
        return steer(p, tgt, fast)

    def go(self, goals_of: Callable[[np.ndarray, float, dict], np.ndarray], fast: float = 1.0) -> Policy:
        """A policy driving each robot towards its goal ((n, 2) from ``goals_of``) by free paths."""
        def policy(p, t, s):
            goals = goals_of(p, t, s)
            out = np.empty((len(p), 2))
            keys = [g.tobytes() for g in np.round(goals, 6)]
            for key in set(keys):
                sel = np.array([k == key for k in keys])
                out[sel] = self.steer_down(p[sel], self.field(goals[sel][:1]), fast)
            return out
        return policy
