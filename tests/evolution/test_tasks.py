"""Each task's fitness ranks a hand-written sensible controller above a random one.

The sensible controllers are experimenter-side scripts that steer by the true pose
(they exist only to test the fitness functions, not as robots): if a task's score
could not tell purposeful behaviour from random wheel signals, evolution could not
either.
"""

import math

import numpy as np
import pytest

from evolution.arena import solid_clearance
from evolution.tasks import TASKS, TaskError, get_task, task_names
from rig.interface import Optics, RobotParams
from sim import SimRig

ROBOT = RobotParams()
STEPS = 300
TRIALS = 6


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def steer(pose, target, fast=1.0):
    """Motors that drive towards target (turn on the spot when far off course)."""
    e = wrap(math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2])
    if abs(e) > 0.6:
        return (-1.0, 1.0) if e > 0 else (1.0, -1.0)
    return (fast, fast * 0.5) if e < -0.15 else ((fast * 0.5, fast) if e > 0.15 else (fast, fast))


def avoid(scene):
    """Forward until something is near ahead, then turn on the spot."""
    def policy(pose, t, state):
        ahead = pose[:2] + 0.18 * np.array([math.cos(pose[2]), math.sin(pose[2])])
        clear = solid_clearance(scene, np.array([ahead[0]]), np.array([ahead[1]]), np.array([t]))[0]
        return (1.0, -1.0) if clear < ROBOT.radius + 0.02 else (1.0, 1.0)
    return policy


def shuttle(a, b):
    def policy(pose, t, state):
        goal = state.setdefault("goal", 0)
        target = (a, b)[goal]
        if math.hypot(pose[0] - target[0], pose[1] - target[1]) < 0.15:
            state["goal"] = 1 - goal
        return steer(pose, target)
    return policy


def sensible(task_name, scene):
    p = TASKS[task_name].params
    if task_name == "wander":
        return lambda pose, t, s: (1.0, 0.5)  # a wide circle: moves, keeps off the wall
    if task_name == "approach-mark":
        m = next(o for o in scene.objects if o.kind == "mark")
        return lambda pose, t, s: steer(pose, (m.x, m.y)) if math.hypot(pose[0] - m.x, pose[1] - m.y) > 0.05 else (0.0, 0.0)
    if task_name == "face-moving":
        o = next(o for o in scene.objects if o.moving)

        def face(pose, t, s):
            x, y = o.position_at(t)
            e = wrap(math.atan2(y - pose[1], x - pose[0]) - pose[2])
            return (0.0, 0.0) if abs(e) < 0.1 else ((-0.5, 0.5) if e > 0 else (0.5, -0.5))
        return face
    if task_name in ("avoid-obstacles", "maze"):
        return avoid(scene)
    if task_name == "between-objects":
        a, b = [(o.x, o.y) for o in scene.objects if o.kind != "mark"][:2]
        # aim beside each post, not into it
        return shuttle((a[0] + 0.2, a[1]), (b[0] + 0.2, b[1]))
    if task_name == "corridor":
        def run(pose, t, s):
            d = s.setdefault("dir", 1)
            if pose[0] * d > scene.arena.width / 2 - 0.3:
                s["dir"] = -d
            return steer(pose, (pose[0] + 0.4 * s["dir"], 0.0))
        return run
    if task_name == "doorway":
        return shuttle((-0.5, 0.0), (0.5, 0.0))
    if task_name == "return-to-place":
        def trip(pose, t, s):
            start = s.setdefault("start", tuple(pose[:2]))
            out = s.setdefault("out", (start[0] * 0.3, start[1] * 0.3))
            if not s.get("back") and math.hypot(pose[0] - out[0], pose[1] - out[1]) < 0.1:
                s["back"] = True
            target = start if s.get("back") else out
            return (0.0, 0.0) if s.get("back") and math.hypot(pose[0] - start[0], pose[1] - start[1]) < 0.05 \
                else steer(pose, target, 0.5)
        return trip
    if task_name == "navigate-points":
        return shuttle(p.get("a", (-0.7, 0.25)), p.get("b", (0.8, -0.2)))
    if task_name == "dynamic-world":
        def orbit(pose, t, s):
            ang = math.atan2(pose[1], pose[0]) + 0.5
            return steer(pose, (0.2 * math.cos(ang), 0.2 * math.sin(ang)), 0.5)
        return orbit
    raise KeyError(task_name)


def run_policy(task, scene, policy_for, seeds):
    n = len(seeds)
    rig = SimRig(n)
    poses0 = np.stack([task.start_pose(s, scene, ROBOT) for s in seeds])
    rig.reset(scene, Optics.blind(), poses0, seed=list(seeds))
    traj = [rig.poses()]
    states = [dict() for _ in range(n)]
    for t in range(STEPS):
        now = rig.poses()
        motors = np.array([policy_for(i)(now[i], t * ROBOT.control_period, states[i]) for i in range(n)])
        rig.step(motors)
        traj.append(rig.poses())
    poses = np.stack(traj, axis=1)
    return task.score(poses, np.zeros((n, STEPS + 1, 0)), scene)


@pytest.mark.parametrize("name", list(TASKS))
def test_each_tasks_fitness_ranks_a_sensible_controller_above_a_random_one(name):
    task = get_task(name)
    scene = task.scene
    seeds = list(range(100, 100 + TRIALS))
    policy = sensible(name, scene)
    good = run_policy(task, scene, lambda i: policy, seeds)
    rng = np.random.default_rng(1)
    rand = run_policy(task, scene, lambda i: (lambda pose, t, s: tuple(rng.uniform(-1, 1, 2))), seeds)
    assert good.mean() > rand.mean() * 1.2 + 1e-9, (good, rand)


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
