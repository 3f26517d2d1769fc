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
