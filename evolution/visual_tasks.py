"""The visual tasks of the Sussex gantry's first results (Harvey, Husbands & Cliff, "Seeing
the light: artificial evolution, real vision", SAB 1994; Jakobi's follow-up): approach a
white target on a dark wall, follow a moving target, go to the triangle and not the square.

Swapping the shapes' places between trials: the triangle-square room is symmetric under
a half turn about its centre but for the shapes, so a trial whose shapes are swapped is,
to the robot, the same trial started from its pose turned half round the centre. A task
with ``swap`` turns the odd trials' starts so (``Task.trial_start``), and pairs them
(``Task.pair_trials``, ``Experiment.paired_swaps``): the odd trial starts from its even
partner's pose, half turned, under the same noise. Every individual meets each start both
ways round, on the gantry as in the sim nobody has to move the shapes between trials, and
only vision can tell which wall holds the triangle: a controller that does not look goes
to the same side in both trials of a pair, and one of them is the square's. Unpaired (runs
made before pairing), each trial's start was drawn on its own, so the turn left the starts
as random as before and such a controller reached the triangle in all four trials of a
worst-of-four one time in sixteen.
"""

from __future__ import annotations

import math

import numpy as np

from evolution.arena import positions
from evolution.tasks import Task, TaskError, _target, _times, progress


def _front(scene, kind: str, gap: float = 0.2) -> np.ndarray:
    """The point ``gap`` m in front of the scene's first shape of ``kind`` (a rectangle
    or triangle), on the floor."""
    sh = next((s for s in scene.shapes if s.kind == kind), None)
    if sh is None:
        raise TaskError(f"scene {scene.name} has no {kind} drawn on it")
    return np.array([sh.x + gap * math.cos(sh.facing), sh.y + gap * math.sin(sh.facing)])


def _near(poses: np.ndarray, p: np.ndarray, reach: float) -> np.ndarray:
    d2 = (poses[:, 1:, 0] - p[0]) ** 2 + (poses[:, 1:, 1] - p[1]) ** 2
    return np.exp(-d2 / reach**2)


def score_target(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """Progress (``evolution.tasks.progress``) towards the point 0.2 m in front of the white rectangle."""
    return progress(poses, _front(scene, "rectangle"))


def score_follow(poses, scene, *, keep: float = 0.3, width: float = 0.15, radius: float = 0.1) -> np.ndarray:
    """Σ_t exp(−((d − keep)/width)²), d from the robot's centre to the moving target's:
    keep about ``keep`` m behind it while it travels."""
    o = _target(scene, moving=True)
    p = positions(o, _times(poses)[1:])
    d = np.hypot(poses[:, 1:, 0] - p[:, 0], poses[:, 1:, 1] - p[:, 1])
    return np.exp(-(((d - keep) / width) ** 2)).sum(axis=-1)


SQUARE_CREDIT = 0.2
"""The share of the triangle's credit that progress towards the square earns."""


def score_shapes(poses, scene, *, radius: float = 0.1, square_credit: float = SQUARE_CREDIT) -> np.ndarray:
    """Progress towards the triangle plus ``square_credit`` (a fifth) of the progress towards
    the square (each the point 0.2 m in front of it).

    Why the square earns anything: under worst-of-trials with the shapes swapped, a robot
    that approaches whichever white shape it sees first meets the square in some trial. When
    that trial scored progress(triangle) − progress(square) (below zero), standing still (0)
    beat every approach that did not yet discriminate, and all 8 seeds' populations settled
    on standing still (45 generations, reports/curriculum). With a fifth of the credit, the
    slope runs still (0) < approach any white shape (at most a fifth of an arrival, about
    50 of 300) < go to the triangle in every trial (about 250), and the level (175) still
    passes only discrimination: an undiscriminating approacher's worst trial is its square.
    """
    return progress(poses, _front(scene, "triangle")) + square_credit * progress(poses, _front(scene, "rectangle"))


REACH = 0.3
"""How near (m) the point in front of a shape a robot's centre must come to have gone to it
(``first_shape``): a body and a half from it, half the room's depth from the other shape."""


def first_shape(poses: np.ndarray, scene, reach: float = REACH) -> str:
    """Which shape a trial's robot went to first: "triangle" or "square", the first whose
    front point (0.2 m before it, as the score's) its centre came within ``reach`` of, or
    "neither"; poses (T+1, 3). The plain measure of discrimination beside the score: the
    score's worst of four mixes choosing the wrong shape with reaching the right one slowly."""
    p = np.asarray(poses, float)[:, :2]
    at = [np.flatnonzero(np.hypot(*(p - _front(scene, k)).T) < reach) for k in ("triangle", "rectangle")]
    first = [a[0] if a.size else np.inf for a in at]
    if not np.isfinite(min(first)):
        return "neither"
    return "triangle" if first[0] <= first[1] else "square"


def goal_points(task: Task, scene, seeds, t: float) -> np.ndarray:
    """Where the scripted controller of a visual task heads at scene time ``t``."""
    name = task.name.partition("+")[0]
    if name == "approach-target":
        return _front(scene, "rectangle")
    if name.startswith("triangle-not-square"):
        return _front(scene, "triangle")
    o = _target(scene, moving=True)
    return np.asarray(o.position_at(t))


VISUAL_TASKS = [
    Task("approach-target", "approach a white rectangle on a dark wall (gantry, SAB 1994)", "white-target",
         score_target, level=175.0, start_region=(-0.8, -0.6, 0.2, 0.6)),
    Task("follow-target", "follow a white post moving round a dark arena (gantry, SAB 1994)", "moving-target",
         score_follow, level=165.0),
    Task("triangle-not-square", "go to the triangle, not the square; their places swapped between trials",
         "triangle-square", score_shapes, level=175.0, start_region=(-0.4, -0.6, 0.4, 0.6), swap=True),
]


FADES = (0.5, 0.75)
"""The square's brightness in the faded steps (the triangle's stays 1)."""


def _faded(b: float) -> Task:
    return Task(f"triangle-not-square-{round(100 * b)}",
                f"triangle-not-square with the square drawn at brightness {b:g}: a step of fading in the distractor",
                f"triangle-dim-square-{round(100 * b)}", score_shapes, level=175.0,
                start_region=(-0.4, -0.6, 0.4, 0.6), swap=True)


FADED_TASKS = [_faded(b) for b in FADES]
"""Steps towards triangle-not-square that fade the distractor in (a shaping succession, not
in the papers): the same room, starts, swaps, score and level, but the square is drawn
dimmer (``FADES``), so a robot can first tell the shapes apart by brightness, then, as the
square brightens to the triangle's white, must tell them apart by shape. The lower half of
the triangle is the wider, so a receptor looking a little below the horizontal sees it
brighter than the square at every start distance (``reports/scripts/shape_signal.py``): a
threshold on brightness learnt on a dim square can rise with it and stay a test of shape.
The pose-aware scripted controller and the degenerate panel score as on triangle-not-square
(neither looks), so the level keeps its meaning. Measured since (reports/curriculum, "More
generations, eyes to the sides, and a fade"): with the seeing rule's eyes given, lineages
evolved on the two steps learnt the brightness cue and lost it as the square brightened; the
threshold did not become a test of shape."""
