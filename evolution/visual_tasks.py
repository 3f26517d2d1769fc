"""The visual tasks of the Sussex gantry's first results (Harvey, Husbands & Cliff, "Seeing
the light: artificial evolution, real vision", SAB 1994; Jakobi's follow-up): approach a
white target on a dark wall, follow a moving target, go to the triangle and not the square.

Swapping the shapes' places between trials: the triangle-square room is symmetric under
a half turn about its centre but for the shapes, so a trial whose shapes are swapped is,
to the robot, the same trial started from its pose turned half round the centre. A task
with ``swap`` turns the odd trials' starts so (``Task.trial_start``): every individual
meets the shapes both ways round, on the gantry as in the sim nobody has to move the
shapes between trials, and only vision can tell which wall holds the triangle.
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


def score_shapes(poses, scene, *, radius: float = 0.1) -> np.ndarray:
    """Progress towards the triangle less progress towards the square (each the point
    0.2 m in front of it): approaching whichever white shape comes first scores below
    zero in the trials where it is the square."""
    return progress(poses, _front(scene, "triangle")) - progress(poses, _front(scene, "rectangle"))


def goal_points(task: Task, scene, seeds, t: float) -> np.ndarray:
    """Where the scripted controller of a visual task heads at scene time ``t``."""
    name = task.name.partition("+")[0]
    if name == "approach-target":
        return _front(scene, "rectangle")
    if name == "triangle-not-square":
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
