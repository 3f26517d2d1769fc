"""`rig tasks` and `rig curriculum` as a user runs them."""

import json
import subprocess
import sys

from evolution.tasks import TASKS

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]


def test_rig_tasks_lists_every_task_on_one_line():
    r = subprocess.run(RIG + ["tasks"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    names = [ln.split()[0] for ln in r.stdout.splitlines()]
    assert names[:len(TASKS)] == list(TASKS) and names[-1] == "NAME+reversal"


def test_rig_curriculum_runs_two_tasks_and_records_where_each_moved_on(tmp_path):
    r = subprocess.run(RIG + ["curriculum", "--tasks", "approach-mark,avoid-obstacles+reversal", "--budget", "2",
                              "--population", "4", "--trials", "1", "--steps", "20", "--out", str(tmp_path / "c")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("moved on after generation") == 2
    plan = json.loads((tmp_path / "c" / "curriculum.json").read_text())
    assert [s["done"] for s in plan["stages"]] == [True, True]
    assert (tmp_path / "c" / "02-avoid-obstacles+reversal" / "fitness.csv").exists()


def test_rig_curriculum_refuses_an_unknown_task_in_one_line(tmp_path):
    r = subprocess.run(RIG + ["curriculum", "--tasks", "approach-mark,fly", "--out", str(tmp_path / "c")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and "unknown task" in r.stderr
    assert not (tmp_path / "c").exists()


def test_rig_curriculum_takes_one_budget_per_task_and_refuses_a_wrong_count_in_one_line(tmp_path):
    common = ["--population", "4", "--trials", "1", "--steps", "20", "--levels", "1e9,1e9"]
    r = subprocess.run(RIG + ["curriculum", "--tasks", "wander,approach-mark", "--budget", "3,1", *common,
                              "--out", str(tmp_path / "c")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    plan = json.loads((tmp_path / "c" / "curriculum.json").read_text())
    assert [(s["budget"], s["generations"]) for s in plan["stages"]] == [(3, 3), (1, 1)]
    for bad in ("3,1,2", "3,x", "0"):
        r = subprocess.run(RIG + ["curriculum", "--tasks", "wander,approach-mark", "--budget", bad, *common,
                                  "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--budget" in r.stderr, r.stderr
        assert not (tmp_path / "bad").exists()


def test_rig_curriculum_confirms_levels_by_the_best_rule_on_128_trials_unless_told_and_a_resume_keeps_its_plans(
        tmp_path):
    common = ["--tasks", "wander", "--budget", "1", "--population", "4", "--trials", "1", "--steps", "20"]
    for extra, want, rule in (([], 128, "best"), (["--level-trials", "0"], 0, "best"),
                              (["--level-trials", "16", "--level-rule", "bound"], 16, "bound"),
                              (["--level-trials", "12", "--level-rule", "point"], 12, "point"),
                              (["--level-trials", "8", "--level-rule", "best"], 8, "best")):
        out = tmp_path / f"c{want}"
        r = subprocess.run(RIG + ["curriculum", *common, *extra, "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        stage = json.loads((out / "curriculum.json").read_text())["stages"][0]
        assert (stage["level_trials"], stage["level_rule"]) == (want, rule)
    r = subprocess.run(RIG + ["curriculum", "--resume", str(tmp_path / "c0"), "--level-rule", "point"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--level-rule" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = subprocess.run(RIG + ["curriculum", *common, "--level-trials", "1", "--out", str(tmp_path / "bad")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "the best rule needs level_trials >= 2" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()
    r = subprocess.run(RIG + ["curriculum", "--resume", str(tmp_path / "c0"), "--level-trials", "8"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--level-trials" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert json.loads((tmp_path / "c0" / "curriculum.json").read_text())["stages"][0]["level_trials"] == 0
    r = subprocess.run(RIG + ["curriculum", *common, "--level-trials", "-1", "--out", str(tmp_path / "bad")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--level-trials" in r.stderr and not (tmp_path / "bad").exists()


def test_rig_curriculum_scores_on_groups_of_trials_when_told_and_a_resume_keeps_its_plans(tmp_path):
    common = ["--tasks", "wander", "--budget", "1", "--population", "4", "--trials", "2", "--steps", "20"]
    for extra, want in (([], 1), (["--trial-groups", "3"], 3)):
        out = tmp_path / f"g{want}"
        r = subprocess.run(RIG + ["curriculum", *common, *extra, "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert json.loads((out / "curriculum.json").read_text())["experiment"]["trial_groups"] == want
        assert f"trial_groups = {want}" in (out / "01-wander" / "config.toml").read_text()
    r = subprocess.run(RIG + ["curriculum", "--resume", str(tmp_path / "g1"), "--trial-groups", "2"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--trial-groups" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = subprocess.run(RIG + ["curriculum", *common, "--trial-groups", "0", "--out", str(tmp_path / "bad")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--trial-groups" in r.stderr and not (tmp_path / "bad").exists()
