"""`rig evolve` and `rig run` as a user runs them: one line per failure, Ctrl-C and resume."""

import csv
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from evolution.genotype import Genotype, save_genotype

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]
QUICK = ["--population", "6", "--trials", "2", "--steps", "40", "--seed", "3"]


def rig(*args, cwd=None, timeout=120):
    return subprocess.run(RIG + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def scores(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def test_evolve_runs_reports_each_generation_and_says_where_the_results_are(tmp_path):
    r = rig("evolve", *QUICK, "--generations", "2", "--out", tmp_path / "run", "--quiet")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("gen ")]
    assert len(lines) == 2
    assert "best" in lines[0] and "median" in lines[0] and "worst" in lines[0] and "alpha" in lines[0]
    assert str(tmp_path / "run") in r.stdout.splitlines()[-1]
    assert (tmp_path / "run" / "episodes" / "gen-0001.mcap").exists()


def test_evolve_with_trial_groups_scores_each_individual_on_that_many_groups(tmp_path):
    r = rig("evolve", *QUICK, "--trial-groups", "3", "--generations", "1", "--record", "all",
            "--out", tmp_path / "run", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "3 groups of 2 trials" in r.stdout and "trial_groups = 3" in (tmp_path / "run" / "config.toml").read_text()
    from rig.record import read_episodes
    trials = {e.meta.trial for e in read_episodes(tmp_path / "run" / "episodes" / "gen-0000.mcap")}
    assert trials == set(range(6))


def test_evolve_with_common_trials_starts_every_individual_of_a_generation_alike(tmp_path):
    r = rig("evolve", *QUICK, "--common-trials", "--generations", "1", "--record", "all", "--out", tmp_path / "run",
            "--quiet")
    assert r.returncode == 0, r.stderr
    assert "trials (common to each generation)" in r.stdout
    assert "common_trials = true" in (tmp_path / "run" / "config.toml").read_text()
    assert "challenge_trials = 64" in (tmp_path / "run" / "config.toml").read_text()   # the default: two rounds
    from rig.record import read_episodes
    starts = {}
    for e in read_episodes(tmp_path / "run" / "episodes" / "gen-0000.mcap"):
        starts.setdefault(e.meta.trial, set()).add(tuple(np.round(e.poses[0], 9)))
    assert sorted(starts) == [0, 1] and all(len(s) == 1 for s in starts.values()) and len(set.union(*starts.values())) == 2


@pytest.mark.parametrize("args, message", [
    (["--population", "1"], "population"),
    (["--trial-groups", "0"], "--trial-groups"),
    (["--challenge-trials", "-1"], "--challenge-trials"),
    (["--fitness", "e7"], "fitness"),
    (["--blind", "--fitness", "e2"], "cannot evolve blind"),
    (["--scene", "no-such-room"], "no such scene"),
    (["--backend", "gantry"], "needs --port"),
    (["--config", "missing.toml"], "no such config file"),
    (["--resume", "nowhere"], "no checkpoint"),
    (["--executor", "ray", "--backend", "gantry", "--port", "x", "--camera", "y"], None),
])
def test_evolve_bad_input_ends_in_one_clear_line_and_a_nonzero_exit(tmp_path, args, message):
    r = rig("evolve", *args, "--generations", "1", cwd=tmp_path)
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rig"), r.stderr
    if message:
        assert message in err[0]
    assert "Traceback" not in r.stderr


def test_ctrl_c_keeps_the_last_whole_generation_and_resume_finishes_the_same_run(tmp_path):
    whole = rig("evolve", *QUICK, "--generations", "4", "--out", tmp_path / "whole", "--quiet")
    assert whole.returncode == 0, whole.stderr
    proc = subprocess.Popen(RIG + ["evolve", *QUICK, "--generations", "4", "--steps", "400", "--out",
                                   str(tmp_path / "cut"), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    # wait for the first whole generation, then interrupt the second
    ckpt = tmp_path / "cut" / "checkpoint.json"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if ckpt.exists() and json.loads(ckpt.read_text())["generation"] >= 1:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err and "Traceback" not in err
    kept = json.loads(ckpt.read_text())["generation"]
    assert kept >= 1
    # the cut run used 400 steps; resuming with another step count is refused ...
    r = rig("evolve", "--resume", tmp_path / "cut", "--steps", "40")
    assert r.returncode != 0 and "changed config" in r.stderr
    # ... and resuming as it was finishes it like an uninterrupted run of the same config
    r = rig("evolve", "--resume", tmp_path / "cut", "--quiet")
    assert r.returncode == 0, r.stderr
    ref = rig("evolve", *QUICK, "--generations", "4", "--steps", "400", "--out", tmp_path / "ref", "--quiet")
    assert ref.returncode == 0
    assert scores(tmp_path / "cut" / "fitness.csv") == scores(tmp_path / "ref" / "fitness.csv")


def test_rig_run_prints_each_trials_score_and_the_worst_for_sighted_and_blind(tmp_path):
    sighted = tmp_path / "sighted.json"
    blind = tmp_path / "blind.json"
    save_genotype(sighted, Genotype(network="01" + "0100000110" * 6 + "1000100010", optics="01110100"))
    save_genotype(blind, Genotype(network="0100000110" * 8, optics="", blind=True))
    for g in (sighted, blind):
        r = rig("run", g, "--trials", "3", "--steps", "50", "--fitness", "e1")
        assert r.returncode == 0, r.stderr
        trial = [ln for ln in r.stdout.splitlines() if ln.strip().startswith("trial")]
        worst = [ln for ln in r.stdout.splitlines() if ln.strip().startswith("worst")]
        assert len(trial) == 3 and len(worst) == 1
        values = [float(ln.split(":")[1]) for ln in trial]
        assert float(worst[0].split(":")[1]) == pytest.approx(min(values), rel=1e-5)


def test_rig_run_pairs_a_swap_tasks_trials_unless_told_to_draw_them_on_their_own(tmp_path):
    from rig.record import read_episodes
    g = tmp_path / "g.json"
    save_genotype(g, Genotype(network="01" + "0100000110" * 6 + "1000100010", optics="01110100"))
    out, starts = {}, {}
    for flag in ("--paired-swaps", "--independent-swaps", None):
        rec = tmp_path / f"{flag}.mcap"
        r = rig("run", g, "--task", "triangle-not-square", "--trials", "4", "--steps", "5", "--record", rec,
                *([flag] if flag else []))
        assert r.returncode == 0, r.stderr
        out[flag] = r.stdout
        starts[flag] = np.stack([e.poses[0] for e in sorted(read_episodes(rec), key=lambda e: e.meta.trial)])
    assert "swaps paired" in out["--paired-swaps"] and "swaps independent" in out["--independent-swaps"]
    assert "swaps paired" in out[None]   # a genotype without a setting: this version's default
    p, q = starts["--paired-swaps"], starts["--independent-swaps"]
    assert np.allclose(p[0::2], q[0::2])                                      # the even trials are the same
    assert np.allclose(p[1::2, :2], -p[0::2, :2], atol=1e-4)                  # paired: the partner half turned
    assert not np.allclose(q[1::2, :2], -q[0::2, :2], atol=1e-4)


@pytest.mark.parametrize("text, message", [
    ("{not json", "not valid JSON"),
    ('{"format": "other/1", "network": "0101", "optics": "00000000"}', "format"),
    ('{"format": "toytown-genotype/1", "network": "01x1", "optics": "00000000", "blind": false}', "other than 0 and 1"),
    ('{"format": "toytown-genotype/1", "network": "", "optics": "00000000", "blind": false}', "empty"),
])
def test_rig_run_refuses_malformed_genotype_files_in_one_line(tmp_path, text, message):
    p = tmp_path / "g.json"
    p.write_text(text)
    r = rig("run", p, "--trials", "1", "--steps", "5")
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "g.json" in err[0] and "Traceback" not in r.stderr, r.stderr
    assert message.lower() in err[0].lower()


def test_rig_run_scores_in_the_runs_setting_with_run_and_on_a_task_with_task(tmp_path):
    r = rig("evolve", *QUICK, "--generations", "1", "--fitness", "e1", "--out", tmp_path / "run", "--quiet",
            "--record", "none")
    assert r.returncode == 0, r.stderr
    g = tmp_path / "g.json"
    save_genotype(g, Genotype(network="0100000110" * 8, optics="01110100"))
    r = rig("run", g, "--run", tmp_path / "run", "--trials", "3")
    assert r.returncode == 0, r.stderr
    assert "E1 over 3 trials of 40 steps" in r.stdout and "setting from --run" in r.stdout
    assert "mean:" in r.stdout and "95% CI" in r.stdout
    r = rig("run", g, "--task", "approach-mark", "--trials", "2", "--steps", "20")
    assert r.returncode == 0, r.stderr
    assert "task approach-mark over 2 trials of 20 steps" in r.stdout


def test_rig_run_refuses_a_directory_that_is_not_a_run_in_one_line(tmp_path):
    g = tmp_path / "g.json"
    save_genotype(g, Genotype(network="0100000110" * 8, optics="01110100"))
    r = rig("run", g, "--run", tmp_path, "--trials", "1", "--steps", "5")
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "not a run directory" in err[0], r.stderr
