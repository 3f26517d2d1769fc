"""``reports/scripts/spin_probe.py``: a shape champion run again with its pivots made spins."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import spin_probe  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"
BEST = RUNS / "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500-triangle-not-square-s3" / "run" / "best.json"


def test_a_pivot_at_the_full_rate_becomes_a_spin_the_same_way_and_nothing_else_changes():
    motors = np.array([
        [0.0, 1.0],     # pivot about the left wheel, turning left  -> spin left
        [1.0, 0.0],     # pivot about the right wheel, turning right -> spin right
        [0.0, -1.0],    # backwards about the left wheel             -> the left wheel forwards
        [-0.9, 0.1],    # quantises to (-1, 0)                        -> the right wheel forwards
        [0.0, 0.5],     # a pivot at half the rate: left alone
        [1.0, 1.0],     # straight
        [1.0, -1.0],    # already a spin
        [0.5, 1.0],     # an arc
        [0.0, 0.0],     # still
    ])
    out, changed = spin_probe.pivots_to_spins(motors)
    np.testing.assert_array_equal(out[:4], [[-1.0, 1.0], [1.0, -1.0], [1.0, -1.0], [-0.9, 1.0]])
    np.testing.assert_array_equal(out[4:], motors[4:])
    assert changed.tolist() == [True] * 4 + [False] * 5
    where = np.array([False, True] + [True] * 7)
    out, changed = spin_probe.pivots_to_spins(motors, where)
    np.testing.assert_array_equal(out[0], motors[0])   # outside ``where``: its own motors
    assert changed.tolist() == [False, True, True, True] + [False] * 5


def test_the_search_probe_stops_changing_a_robot_once_it_has_faced_the_triangle_even_if_it_turns_away():
    goal = np.array([0.0, 1.0])
    hook = spin_probe.SpinHook("search", goal)
    pivot = np.array([[0.0, 1.0], [0.0, 1.0]])
    away = np.array([[0.0, 0.0, -math.pi / 2], [0.0, 0.0, -math.pi / 2]])   # both face away (−y)
    out = hook(0, pivot, away)
    np.testing.assert_array_equal(out, [[-1.0, 1.0], [-1.0, 1.0]])
    facing_one = np.array([[0.0, 0.0, math.pi / 2], [0.0, 0.0, -math.pi / 2]])   # robot 0 now faces it
    np.testing.assert_array_equal(hook(1, pivot, facing_one), [[0.0, 1.0], [-1.0, 1.0]])
    np.testing.assert_array_equal(hook(2, pivot, away), [[0.0, 1.0], [-1.0, 1.0]])   # robot 0 has faced it
    assert (hook.changed, hook.steps) == (4, 6)
    np.testing.assert_array_equal(hook(0, pivot, facing_one), [[0.0, 1.0], [-1.0, 1.0]])   # a new trial: reset
    backwards = spin_probe.SpinHook("search", goal, reverse=True)      # a robot that drives in reverse faces with its back
    np.testing.assert_array_equal(backwards(0, pivot, away), [[0.0, 1.0], [0.0, 1.0]])
    always = spin_probe.SpinHook("always", goal)
    np.testing.assert_array_equal(always(0, pivot, facing_one), [[-1.0, 1.0], [-1.0, 1.0]])
    with pytest.raises(ValueError, match="probe must be one of"):
        spin_probe.SpinHook("sometimes", goal)


def test_run_batch_drives_the_wheels_with_what_the_motor_hook_returns_and_records_it():
    seen = []

    def still(t, motors, poses):
        seen.append((t, motors.shape, poses.shape))
        return np.zeros_like(motors)

    scores, eps = spin_probe.trials(BEST, 4, 9300, still)
    assert [s[0] for s in seen] == list(range(300)) and seen[0][1:] == ((4, 2), (4, 3))
    for e in eps:
        assert np.all(np.asarray(e.motors) == 0.0)
        assert np.allclose(e.poses[:, :2], e.poses[0, :2], atol=1e-9)   # wheels still, so is the robot
    moving, _ = spin_probe.trials(BEST, 4, 9300)
    assert not np.array_equal(scores, moving)


def test_the_unchanged_champion_scores_what_rig_run_prints_for_the_same_trials():
    scores, _ = spin_probe.trials(BEST, 8, 9300)
    r = subprocess.run([sys.executable, "-m", "rig", "run", str(BEST), "--trials", "8", "--seed", "9300"],
                       capture_output=True, text=True, check=True, cwd=ROOT)
    printed = [float(ln.split(":")[1]) for ln in r.stdout.splitlines() if ln.strip().startswith("trial ")]
    np.testing.assert_allclose(scores, printed, rtol=1e-5)


def test_the_probe_pairs_each_probe_with_the_unchanged_champion_on_the_same_groups():
    res = spin_probe.probe(BEST, 8, 9300)
    base = res["unchanged"]["worsts"]
    assert len(base) == 2 and res["unchanged"]["changed"] == 0.0
    for k in spin_probe.PROBES:
        np.testing.assert_allclose(res[k]["difference"].mean, np.mean(res[k]["worsts"] - base))
    assert 0.0 < res["search"]["changed"] <= res["always"]["changed"]
    lines = spin_probe.lines("s3", res, 175.0)
    assert lines[0].startswith("s3 (drives in reverse): unchanged") and len(lines) == 3
    assert spin_probe.over([res, res], 175.0)[1].startswith("  search: ")


def test_bad_command_lines_end_in_one_line_and_a_non_zero_exit(tmp_path, script):
    def run(*args):
        return script("spin_probe.py", *args)
    r = run("--trials", "10", str(BEST))
    assert r.returncode == 2 and "multiple of 4" in r.stderr.strip().splitlines()[-1]
    r = run(str(tmp_path / "nothing.json"))
    assert r.returncode == 2 and "no such genotype file" in r.stderr.strip().splitlines()[-1]
    follow = RUNS / "onbest-wander-gantry-s1" / "03-follow-target" / "best.json"   # another task's champion
    r = run("--trials", "8", str(follow))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "not a triangle-not-square genotype" in lines[0]
