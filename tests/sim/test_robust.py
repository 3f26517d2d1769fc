"""The robust sim (``sim.robust``): per-trial variation from the trial's seed, twins identical,
batch-independent, the plain sim at strength 0, and bit-exact resume and executors in evolution."""

import math

import numpy as np
import pytest

from evolution.config import ConfigError, Experiment
from evolution.executors import LocalExecutor, ProcessExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.interface import Optics, RobotParams, wheel_kinematics
from rig.scene import cylinder
from sim import SimParams, SimRig
from sim.robust import RESPONSES, RobustSimRig, RobustSpec, draw_variation

EYES = Optics.paired(math.pi / 3, math.pi / 5)
SEEDS = np.array([11, 22, 33, 44, 55, 66, 77, 88], dtype=np.uint64)
STARTS = np.array([[0.6 * math.cos(a), 0.6 * math.sin(a), a] for a in np.linspace(0, 6, 8)])   # facing the wall


def drive(rig, steps=80, motors=None):
    rig.reset(cylinder(), EYES, STARTS[: rig.robots], seed=SEEDS[: rig.robots])
    m = np.ones((rig.robots, 2)) if motors is None else motors
    out = []
    for t in range(steps):
        obs = rig.step(m if t % 20 < 15 else -m)      # into the wall, out again
        out.append((rig.poses(), obs.eyes, obs.touch))
    return out


def test_the_numba_and_numpy_twins_stay_identical_under_every_variation():
    rig = RobustSimRig(8, strength=1.5, backend="numba")
    a = drive(rig)
    assert len({v.response for v in rig.variations}) == len(RESPONSES)      # every response group is exercised
    b = drive(RobustSimRig(8, strength=1.5, backend="numpy"))
    for (pa, ea, ta), (pb, eb, tb) in zip(a, b):
        assert np.array_equal(pa, pb) and np.array_equal(ea, eb) and np.array_equal(ta, tb)


def test_an_episode_is_the_same_alone_as_in_any_batch():
    whole = drive(RobustSimRig(8, strength=1.0))
    rig = RobustSimRig(2, strength=1.0)
    rig.reset(cylinder(), EYES, STARTS[[2, 5]], seed=SEEDS[[2, 5]])
    for t, (p, e, _) in enumerate(whole):
        m = np.ones((2, 2)) if t % 20 < 15 else -np.ones((2, 2))
        obs = rig.step(m)
        assert np.array_equal(rig.poses(), p[[2, 5]]) and np.array_equal(obs.eyes, e[[2, 5]])


def test_strength_zero_is_the_plain_sim_bit_for_bit():
    robust = drive(RobustSimRig(8, strength=0.0))
    plain = drive(SimRig(8))
    for (pa, ea, ta), (pb, eb, tb) in zip(robust, plain):
        assert np.array_equal(pa, pb) and np.array_equal(ea, eb) and np.array_equal(ta, tb)


def test_the_variation_comes_from_the_trial_seed_and_spans_every_response():
    spec = RobustSpec()
    v1, v2 = draw_variation(7, 2, spec), draw_variation(7, 2, spec)
    assert np.array_equal(v1.gains, v2.gains) and np.array_equal(v1.wheels, v2.wheels) and v1.response == v2.response
    many = [draw_variation(s, 2, spec) for s in range(300)]
    assert {v.response for v in many} == set(range(len(RESPONSES)))
    gains = np.array([v.gains for v in many])
    offsets = np.array([v.offsets for v in many])
    wheels = np.array([v.wheels for v in many])
    assert 0.85 <= gains.min() < 0.87 and 1.13 < gains.max() <= 1.15
    assert -0.05 <= offsets.min() < -0.045 and 0.045 < offsets.max() <= 0.05
    assert 0.9 <= wheels.min() and wheels.max() <= 1.1 and abs(np.corrcoef(wheels.T)[0, 1]) < 0.2   # wheels apart


def test_receptors_read_through_the_trials_gain_and_offset():
    rig = RobustSimRig(8, strength=1.0, noise=False)
    plain = SimRig(8, noise=False)
    still = np.zeros((8, 2))
    a = rig.reset(cylinder(), EYES, STARTS, seed=SEEDS)
    b = plain.reset(cylinder(), EYES, STARTS, seed=SEEDS)
    g = np.array([v.gains for v in rig.variations])
    o = np.array([v.offsets for v in rig.variations])
    assert np.allclose(a.eyes, np.clip(g * b.eyes + o, 0, 1))
    assert not np.allclose(a.eyes, b.eyes)
    assert np.allclose(rig.step(still).eyes, np.clip(g * plain.step(still).eyes + o, 0, 1))


def test_each_wheel_turns_at_its_trials_speed_scale():
    rig = RobustSimRig(8, strength=1.0, noise=False)
    rig.reset(cylinder(), Optics.blind(), np.zeros((8, 3)), seed=SEEDS)
    rig.step(np.ones((8, 2)))
    rp = RobotParams()
    w = np.array([v.wheels for v in rig.variations])
    want = wheel_kinematics(np.zeros((8, 3)), rp.full_speed * w[:, 0], rp.full_speed * w[:, 1], rp.control_period, rp)
    assert np.allclose(rig.poses(), want)
    assert np.ptp(rig.poses()[:, 0]) > 1e-3                 # the trials differ


def test_the_widened_noise_is_wider():
    wide = RobustSimRig(1, SimParams(), strength=1.0).spec
    assert wide.noise_scale == 2.0 and RobustSpec().at(0.5).noise_scale == 1.5
    with pytest.raises(ValueError, match="strength"):
        RobustSpec().at(-1)


def test_the_robust_setting_is_a_checked_config_field():
    assert Experiment(robust=1.0).robust == 1.0
    with pytest.raises(ConfigError, match="robust"):
        Experiment(robust=-0.5)
    with pytest.raises(ConfigError, match="backend sim"):
        Experiment(robust=1.0, backend="gantry")


SMALL = Experiment(fitness="e3", population=8, generations=3, trials=2, steps=40, seed=3, record="none", robust=1.0)


def _evolve(root, executor, generations=None, resume=False):
    ev = Evolution.resume(RunDir(root), cylinder()) if resume else Evolution(SMALL, RunDir(root), cylinder())
    if not resume:
        ev.start()
    while not ev.done and (generations is None or ev.generation < generations):
        ev.step(executor)
    ev.close()
    return (root / "checkpoint.json").read_text(), [r.split(",")[:10] for r in (root / "fitness.csv").read_text().splitlines()]


def test_robust_evolution_resumes_and_crosses_executors_bit_for_bit(tmp_path):
    whole = _evolve(tmp_path / "whole", LocalExecutor())
    _evolve(tmp_path / "part", LocalExecutor(), generations=1)
    assert _evolve(tmp_path / "part", LocalExecutor(), resume=True) == whole
    pool = ProcessExecutor(2)
    try:
        assert _evolve(tmp_path / "pool", pool) == whole
    finally:
        pool.close()
    plain = Evolution(SMALL.replace(robust=0.0), RunDir(tmp_path / "plain"), cylinder())
    plain.start()
    plain.step(LocalExecutor())
    plain.close()
    assert (tmp_path / "plain" / "fitness.csv").read_text().splitlines()[1].split(",")[:10] != whole[1][1]   # it matters
