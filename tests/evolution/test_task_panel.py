"""Each task's score means the task: every degenerate controller of the panel (stand
still, spin, one-wheel spin, straight, arc, wall following, random wheel signals)
scores below the task's level, and the scripted pose-aware controller above it, as the
worst of four trials over many start seeds."""

import numpy as np
import pytest

from evolution.panel import degenerate_panel, run_policy, worst_of
from evolution.scripted import scripted
from evolution.tasks import TASKS, get_task

SEEDS = range(5000, 5032)   # 32 trials: 8 fitness samples of worst-of-4
STEPS = 300


@pytest.mark.parametrize("name", list(TASKS))
def test_every_degenerate_controller_scores_below_the_level_and_the_scripted_one_above(name):
    task = get_task(name)
    for label, policy in degenerate_panel(task.scene).items():
        fit = worst_of(run_policy(task, policy, SEEDS, STEPS), 4)
        assert fit.max() < task.level, f"{name}: degenerate '{label}' reaches {fit.max():.4g} >= level {task.level:g}"
    good = worst_of(run_policy(task, scripted(task), SEEDS, STEPS), 4)
    assert np.median(good) > task.level, f"{name}: scripted median {np.median(good):.4g} <= level {task.level:g}"
