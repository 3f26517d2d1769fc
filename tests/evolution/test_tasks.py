"""Task starts, motor polarity reversal and names. That each task's score means the task
(degenerate controllers below the level, a scripted one above) is
``test_task_panel.py``."""

import numpy as np
import pytest

from evolution.arena import solid_clearance
from evolution.tasks import TASKS, TaskError, get_task, task_names
from rig.interface import RobotParams

ROBOT = RobotParams()


def test_task_starts_are_clear_of_every_object_and_deterministic():
    for name, task in TASKS.items():
        scene = task.scene
        for seed in range(20):
            p = task.start_pose(seed, scene, ROBOT)
            assert solid_clearance(scene, p[:1], p[1:2])[0] >= ROBOT.radius
            assert np.array_equal(p, task.start_pose(seed, scene, ROBOT))


def test_reversal_tasks_flip_each_motor_at_random_per_trial():
    t = get_task("avoid-obstacles+reversal")
    assert t.reversal and t.scene_name == "obstacles"
    draws = np.array([t.polarity(s) for s in range(400)])
    assert set(np.unique(draws)) == {-1.0, 1.0}
    assert 0.4 < (draws == -1).mean() < 0.6
    assert np.array_equal(get_task("avoid-obstacles").polarity(3), [1.0, 1.0])
    assert len(task_names()) == 2 * len(TASKS)


def test_unknown_tasks_are_refused_with_the_list():
    with pytest.raises(TaskError, match="unknown task"):
        get_task("fly")
    with pytest.raises(TaskError, match="unknown task"):
        get_task("maze+backwards")


def _out_and_back(out: float, end: float, steps: int = 300) -> np.ndarray:
    """One trial's poses (1, steps + 1, 3): from (0, 0) along x to ``out`` m, then back to ``end`` m."""
    half = steps // 2
    x = np.concatenate([np.linspace(0.0, out, half + 1), np.linspace(out, end, steps - half + 1)[1:]])
    return np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)[None]


def test_return_to_place_scores_a_slope_from_leaving_to_coming_back():
    from evolution.tasks import AWAY_CREDIT, score_return
    task = get_task("return-to-place")
    score = lambda out, end: float(score_return(_out_and_back(out, end), task.scene)[0])  # noqa: E731
    assert score(0.25, 0.0) == 0.0                          # never beyond 0.3 m: no excursion
    far = score(1.0, 1.0)                                   # left, never came back
    assert far == pytest.approx(AWAY_CREDIT * 0.7, abs=1e-3)   # a fifth of the excursion (0.7)
    ends = [score(1.0, e) for e in (1.0, 0.7, 0.5, 0.3, 0.1, 0.0)]
    assert all(b > a for a, b in zip(ends, ends[1:]))      # every step nearer the start scores more
    assert score(1.0, 0.6) > far + 0.02                     # 0.6 m short already earns (no cliff)
    assert score(1.0, 0.6) < task.level < score(0.8, 0.05)  # the level needs the return
    assert score(2.0, 0.0) == score(1.0, 0.0)               # the excursion counts to 1 m
