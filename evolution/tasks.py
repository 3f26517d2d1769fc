"""The task curriculum of paper §6.1: a scene, a distribution of start poses, and an
automatic fitness from the experimenter's view (poses and the scene), per task.

Each ``level`` (the curriculum's default stopping rule) is about 0.7 of what the task's
scripted, pose-aware controller (``evolution.scripted``) scores as the worst of four
trials (its median over start seeds), and above what every degenerate controller of
``evolution.panel`` scores (stand still, spin, one-wheel spin, straight, arc, wall
following, random wheel signals): ``tests/evolution/test_task_panel.py`` checks both.

Every score is higher-is-fitter and computed from the trial's poses (n, T+1, 3), never
from anything the robot senses. ``Task.level`` is the default stopping level of
``rig curriculum`` (a score a competent controller reaches, stated per task). Any task
runs "subject to arbitrary polarity reversal of the motor outputs" as ``NAME+reversal``:
each trial then flips the sign of each motor with probability ½, drawn from the trial's
seed, so the controller has to work out which way its wheels turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from evolution.arena import positions, random_free_pose, solid_clearance
from evolution.fitness import e3_distance_centre, step_distances
from rig.interface import RobotParams, ToytownError
from rig.scene import Scene, load_scene

CONTROL_PERIOD = RobotParams().control_period
CONTACT = 0.005
"""m: a body closer than this to a wall or object is touching it."""


class TaskError(ToytownError, ValueError):
    """An unknown task name or a task that cannot run in its scene."""


@dataclass(frozen=True)
class Task:
    name: str
    summary: str
    scene_name: str
    score_fn: Callable[..., np.ndarray]
    level: float
    start_region: tuple[float, float, float, float] | None = None
    reversal: bool = False
    params: dict = field(default_factory=dict)
    backend_options: dict = field(default_factory=dict)
    swap: bool = False       # odd trials start half-turned about the centre (evolution.visual_tasks)

    @property
    def scene(self) -> Scene:
        return load_scene(self.scene_name)

    def start_pose(self, seed: int, scene: Scene, robot: RobotParams) -> np.ndarray:
        """A random start clear of every wall and object, from the trial's seed."""
        rng = np.random.default_rng(np.random.SeedSequence([seed, 0]))
        return random_free_pose(rng, scene, robot.radius, self.start_region)

    def trial_start(self, pose: np.ndarray, trial: int) -> np.ndarray:
        """The start of trial ``trial`` from its random ``pose``: a ``swap`` task turns the
        odd trials' starts half round the room's centre (the shapes' places swapped, to
        the robot: ``evolution.visual_tasks``), so every individual meets both; with
        ``pair_trials`` the odd trial is its even partner's start, half turned."""
        if not (self.swap and trial % 2):
            return pose
        return np.array([-pose[0], -pose[1], (pose[2] + 2 * math.pi) % (2 * math.pi) - math.pi])

    def pair_trials(self, specs):
        """``specs`` ((individual, trial, seed) tuples or ``EpisodeSpec``) with, in a ``swap``
        task, each odd trial given the seed of its even partner (same individual, trial − 1)
        where the partner is among them: the pair then starts from one pose and its half
        turn, under the same noise, so the pair is one start with the shapes' places swapped
        (``Experiment.paired_swaps``). A controller that cannot tell the shapes apart goes to
        the same side in both and meets the square in one of them. Other tasks' specs come
        back as they are, and an odd trial whose partner is absent keeps its own seed."""
        specs = list(specs)
        if not self.swap:
            return specs

        def fields_of(s):
            return (s.individual, s.trial, s.seed) if hasattr(s, "seed") else tuple(s)

        seed_of = {(int(i), int(t)): seed for i, t, seed in map(fields_of, specs)}
        out = []
        for s in specs:
            i, t, seed = fields_of(s)
            if t % 2 and (i, t - 1) in seed_of:
                seed = seed_of[(i, t - 1)]
            out.append(replace(s, seed=seed) if hasattr(s, "seed") else (i, t, seed))
        return out

    def trial_starts(self, seeds, scene: Scene, robot: RobotParams, paired: bool = True) -> tuple[np.ndarray, list[int]]:
        """(start poses (n, 3), noise seeds) of one trial per seed, trial k of a fitness
        sample of four being k mod 4, swapped and (``paired``) paired as a run's trials are:
        for the scripts and the panel that run controllers outside a run."""
        specs = [(0, k, int(s)) for k, s in enumerate(seeds)]
        if paired:
            specs = self.pair_trials(specs)
        used = [s for _, _, s in specs]
        return np.stack([self.trial_start(self.start_pose(s, scene, robot), k % 4) for k, s in enumerate(used)]), used

    def polarity(self, seed: int) -> np.ndarray:
        """The trial's motor polarity (±1 per motor); all +1 unless the task reverses."""
        if not self.reversal:
            return np.ones(2)
        rng = np.random.default_rng(np.random.SeedSequence([seed, 3]))
        return np.where(rng.random(2) < 0.5, -1.0, 1.0)

    def score(self, poses: np.ndarray, eyes: np.ndarray, scene: Scene, mask=None) -> np.ndarray:
        return self.score_fn(poses, scene, **self.params)


def _times(poses: np.ndarray) -> np.ndarray:
    return np.arange(poses.shape[-2]) * CONTROL_PERIOD


def _solids(scene: Scene):
    return [o for o in scene.objects if o.kind != "mark"]


def _target(scene: Scene, kind: str | None = None, moving: bool | None = None, index: int = 0):
    objs = [o for o in scene.objects if (kind is None or o.kind == kind) and (moving is None or o.moving == moving)]
    if len(objs) <= index:
        raise TaskError(f"scene {scene.name} lacks the object this task scores against ({kind or 'any'} #{index})")
    return objs[index]


def _body_clear(poses: np.ndarray, scene: Scene, radius: float) -> np.ndarray:
    """(n, T) whether each body is clear of walls and objects after each step."""
    t = _times(poses)[1:]
    c = solid_clearance(scene, poses[:, 1:, 0], poses[:, 1:, 1], t)
    return c - radius >= CONTACT


# ------------------------------------------------------------------- the scores

def progress_steps(poses: np.ndarray, goal) -> np.ndarray:
    """(n, T) clip(1 − d(t)/d(0), 0, 1) for t = 1 .. T: ``progress``'s terms, step by step."""
    d = np.hypot(poses[..., 0] - goal[0], poses[..., 1] - goal[1])
    return np.clip(1.0 - d[:, 1:] / np.maximum(d[:, :1], 1e-9), 0.0, 1.0)


def progress(poses: np.ndarray, goal) -> np.ndarray:
    """Σ_t clip(1 − d(t)/d(0), 0, 1): progress towards ``goal`` (x, y), d the distance of
    the robot's centre from it. Standing still or moving away scores 0, arriving and
    staying scores about a point a step; it rewards every step of the way (a score of
    nearness alone, Σ exp(−d²/r²), gives evolution nothing to climb far from the goal)."""
    return progress_steps(poses, goal).sum(axis=-1)


def score_approach(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """Progress (``progress``) towards the dark mark's centre."""
    m = _target(scene, "mark")
    return progress(poses, (m.x, m.y))


def score_face(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """Σ_t (1 + cos e)/2: e the angle between the heading and the bearing of the mover."""
    o = _target(scene, moving=True)
    p = positions(o, _times(poses)[1:])
    bearing = np.arctan2(p[:, 1] - poses[:, 1:, 1], p[:, 0] - poses[:, 1:, 0])
    return ((1.0 + np.cos(bearing - poses[:, 1:, 2])) / 2).sum(axis=-1)


def score_avoid(poses, scene, *, cell: float = 0.2, keep_off: float = 0.4, radius: float = 0.1) -> np.ndarray:
    """Coverage among the obstacles: the distinct floor cells (``cell`` m square) entered
    on steps that end clear of every wall and object, counting only cells whose centre
    lies ``keep_off`` m inside the arena's wall (so circling on the spot, or following
    the room's wall, covers next to nothing; path length alone rewarded the spin)."""
    from evolution.arena import arena_clearance
    clear = _body_clear(poses, scene, radius)
    ix = np.floor(poses[:, 1:, 0] / cell)
    iy = np.floor(poses[:, 1:, 1] / cell)
    inner = arena_clearance(scene, (ix + 0.5) * cell, (iy + 0.5) * cell) > keep_off
    codes = np.where(clear & inner, (ix + 1000) * 4096 + (iy + 1000), -1.0)
    return np.array([len(np.unique(c[c >= 0])) for c in codes], dtype=float)


def _shuttle(poses: np.ndarray, a: np.ndarray, b: np.ndarray, reach: float) -> np.ndarray:
    """Arrivals alternating between points a and b, plus progress towards the next one."""
    n, steps = poses.shape[0], poses.shape[1] - 1
    xy = poses[:, 1:, :2]
    da = np.hypot(*(xy - a).transpose(2, 0, 1))
    db = np.hypot(*(xy - b).transpose(2, 0, 1))
    start = poses[:, 0, :2]
    going_to_a = np.hypot(*(start - a).T) > np.hypot(*(start - b).T)  # head for the farther one first
    count = np.zeros(n)
    best = np.full(n, np.inf)
    gap = float(np.hypot(*(a - b)))
    for t in range(steps):
        d = np.where(going_to_a, da[:, t], db[:, t])
        best = np.minimum(best, d)
        arrived = d < reach
        count += arrived
        going_to_a = np.where(arrived, ~going_to_a, going_to_a)
        best = np.where(arrived, np.inf, best)
    progress = np.where(np.isfinite(best), np.clip(1.0 - best / gap, 0.0, 1.0), 0.0)
    return count + progress


def score_between(poses, scene, *, reach: float = 0.15, radius: float = 0.1) -> np.ndarray:
    """Shuttling between the first two solid objects: alternate arrivals within ``reach``
    of each one's surface, plus progress towards the next (a fraction of one)."""
    sol = _solids(scene)
    if len(sol) < 2:
        raise TaskError(f"scene {scene.name} needs two objects to move between")
    a, b = (np.array([o.x, o.y]) for o in sol[:2])
    return _shuttle(poses, a, b, reach + max(sol[0].radius, sol[1].radius))


def score_corridor(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """Σ_t |Δx(t)| · exp(−y²/c): travel along the corridor's length (x) while central,
    c such that the weight is 0.01 at the walls' inner faces less the body."""
    if scene.arena.shape != "rectangle":
        raise TaskError(f"scene {scene.name}: the corridor task needs a rectangular arena")
    half = scene.arena.depth / 2 - radius
    c = half**2 / math.log(100.0)
    dx = np.abs(np.diff(poses[..., 0], axis=-1))
    return (dx * np.exp(-poses[:, 1:, 1] ** 2 / c)).sum(axis=-1)


def score_doorway(poses, scene, *, door: tuple[float, float] = (0.0, 0.0), axis: str = "x", radius: float = 0.1) -> np.ndarray:
    """Passes through the doorway (crossings of the dividing line, which only the door
    allows), plus how near the robot came to the door (a fraction of one)."""
    k = 0 if axis == "x" else 1
    side = np.sign(poses[..., k] - door[k])
    crossings = (np.abs(np.diff(side, axis=-1)) > 1).sum(axis=-1)
    d = np.hypot(poses[:, 1:, 0] - door[0], poses[:, 1:, 1] - door[1])
    return crossings + np.clip(1.0 - d.min(axis=-1) / scene.arena.half_extent, 0.0, 1.0)


def score_explore(poses, scene, *, cell: float = 0.2, centre_clear: float = 0.2, radius: float = 0.1) -> np.ndarray:
    """Exploration: the distinct floor cells (``cell`` m square) visited whose centre lies
    at least ``centre_clear`` m from every wall (the middles of the maze's corridors):
    following one wall at body's length keeps to the cells beside it, which do not count."""
    ix = np.floor(poses[..., 0] / cell)
    iy = np.floor(poses[..., 1] / cell)
    mid = solid_clearance(scene, (ix + 0.5) * cell, (iy + 0.5) * cell) >= centre_clear
    codes = np.where(mid, (ix + 1000) * 4096 + (iy + 1000), -1.0)
    return np.array([len(np.unique(c[c >= 0])) for c in codes], dtype=float)


AWAY_CREDIT = 0.2
"""The share of ``score_return``'s credit that an excursion earns however far from its start a
robot ends (a fifth, as the square's share in ``evolution.visual_tasks.score_shapes``)."""


def score_return(poses, scene, *, reach: float = 0.35, leave: float = 0.3, radius: float = 0.1,
                 away_credit: float = AWAY_CREDIT) -> np.ndarray:
    """Leave the start place and come back: the excursion E = clip(min(d_max, 1 m) − ``leave``,
    0, 0.7), d_max the farthest the robot's centre went from its start, times
    ``away_credit`` + (1 − ``away_credit``) · exp(−d_end²/``reach``²), d_end its distance from the
    start at the end. Spinning or circling near the start never leaves it, so scores 0.

    Why not E · exp(−d_end²/0.2²), the score until 2026-12-25: a robot that left and did not
    come back scored nothing, and one that came back only to within half a metre almost
    nothing (exp(−6) of its excursion), so nothing but a full return scored, and evolution had
    no slope to climb (every seed's best on fresh trials below 0.01 of the level of 0.3 after 40
    generations, reports/curriculum). Now the slope runs: still (0) < leaving and ending
    anywhere (a fifth of the excursion, at most 0.14) < ending nearer the start, over the
    ``reach`` of 0.35 m < the scripted out-and-back (≈ 0.45 as the worst of four). The level
    (0.3) needs an excursion and an end within about 0.35 m of the start: no degenerate
    controller of the panel passes it (``tests/evolution/test_task_panel.py``).
    """
    start = poses[:, :1, :2]
    d = np.hypot(*(poses[..., :2] - start).transpose(2, 0, 1))
    away = np.clip(np.minimum(d.max(axis=-1), 1.0) - leave, 0.0, 1.0 - leave)
    return away * (away_credit + (1.0 - away_credit) * np.exp(-(d[:, -1] ** 2) / reach**2))


def score_navigate(poses, scene, *, a=(-0.7, 0.25), b=(0.8, -0.2), reach: float = 0.2, radius: float = 0.1) -> np.ndarray:
    """Navigation between two specified points (nothing marks them): alternate arrivals
    within ``reach`` of each, plus progress towards the next; the route is the robot's."""
    return _shuttle(poses, np.array(a, float), np.array(b, float), reach)


def score_dynamic(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """E3's Σ D · Σ G, counting only the steps that end clear of walls and movers."""
    clear = _body_clear(poses, scene, radius)
    d = (step_distances(poses) * clear).sum(axis=-1)
    from evolution.fitness import e3_centre_gaussian
    g = (e3_centre_gaussian(poses, scene.arena.inscribed()) * clear).sum(axis=-1)
    return d * g


def score_e3(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """The paper's E3 in the scene (Σ D · Σ G about the arena's centre)."""
    return e3_distance_centre(poses, None, scene.arena.inscribed())


TASKS: dict[str, Task] = {t.name: t for t in [
    Task("wander", "the paper's E3 in the empty cylinder: keep moving, keep to the centre (§5)", "cylinder",
         score_e3, level=120.0),
    Task("approach-mark", "move towards an object: a dark mark on the floor", "dark-mark", score_approach,
         level=175.0),
    Task("face-moving", "rotate to face an object moving round the room", "moving-object", score_face,
         level=205.0),
    Task("avoid-obstacles", "keep moving among obstacles without touching them", "obstacles", score_avoid,
         level=8.0),
    Task("between-objects", "shuttle between two dark posts", "two-objects", score_between, level=3.0),
    Task("corridor", "move along the centre of a striped corridor", "striped-corridor", score_corridor,
         level=3.2),
    Task("doorway", "find the doorway in a dividing wall and pass through it", "doorway", score_doorway,
         level=3.5),
    Task("maze", "explore a simple maze: visit as much of its floor as possible", "maze", score_explore,
         level=16.0),
    Task("return-to-place", "leave the start place and come back to it", "obstacles", score_return,
         level=0.3),
    Task("navigate-points", "travel between two specified points by a route of its own", "obstacles",
         score_navigate, level=2.0),
    Task("dynamic-world", "keep moving near the centre, clear of a moving obstacle", "moving-object",
         score_dynamic, level=260.0),
]}


from evolution.visual_tasks import FADED_TASKS, VISUAL_TASKS  # noqa: E402  (they build on the helpers above)

TASKS.update({t.name: t for t in VISUAL_TASKS + FADED_TASKS})


def task_names() -> list[str]:
    return list(TASKS) + [f"{n}+reversal" for n in TASKS]


def get_task(name: str) -> Task:
    """A task by name; ``NAME+reversal`` is NAME with random motor polarity per trial."""
    base, plus, mod = name.partition("+")
    if base not in TASKS or (plus and mod != "reversal"):
        raise TaskError(f"unknown task {name!r} (see `rig tasks`: {', '.join(TASKS)}, each also as NAME+reversal)")
    t = TASKS[base]
    if plus:
        t = replace(t, name=name, summary=t.summary + ", under random motor polarity reversal", reversal=True)
    return t
