"""``curriculum_report.py regroup``: a stage run again from the previous stage's population,
with groups of trials and confirmed levels."""

from __future__ import annotations

import csv
import json
import math
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import curriculum_report  # noqa: E402


def _source(tmp_path, monkeypatch, seed: int, tasks: list[str]):
    """A to-level-like curriculum ``tolevel-wander-gantry-sSEED`` of ``tasks`` (one generation a
    stage, levels out of reach) in ``tmp_path``, which stands for the runs folder; returns it and
    the stage before the last, reopened."""
    from evolution.config import Experiment
    from evolution.curriculum import Curriculum
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    monkeypatch.setattr(curriculum_report, "RUNS", tmp_path)
    src = tmp_path / f"tolevel-wander-gantry-s{seed}"
    base = Experiment(seed=seed, record="none", population=4, steps=20, trials=2, genetic_receptors=True,
                      initial_genes=24)
    Curriculum.plan(src, tasks, base, budget=1, levels=[1e9] * len(tasks), level_trials=0).run(LocalExecutor())
    prev = tasks[-2]
    stage = Evolution.resume(RunDir(src / f"{len(tasks) - 1:02d}-{prev}"), get_task(prev).scene)
    stage.close()
    return src, stage


def _reopened(run: Path):
    """A triangle-not-square run reopened at its checkpoint and closed again (its experiment, population)."""
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    ev = Evolution.resume(RunDir(run), get_task("triangle-not-square").scene)
    ev.close()
    return ev


@pytest.mark.parametrize("paired", [False, True])
def test_a_regrouped_stage_starts_from_the_previous_stages_last_population_with_its_own_setting(tmp_path, monkeypatch,
                                                                                                  paired):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    src, seed_stage = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])

    line = curriculum_report._regroup((src, "triangle-not-square", 2, 3, 8, "point", True, False, paired, False, False, False))
    dst = tmp_path / f"{'paired-' if paired else ''}grouped3-elevated-triangle-not-square-s3"
    assert line.startswith(dst.name) and "2 generations" in line
    rec = json.loads((dst / "grouped.json").read_text())
    assert (rec["generations"], rec["reached_at"], rec["level_trials"]) == (2, None, 8)
    ev = Evolution.resume(RunDir(dst / "run"), get_task("triangle-not-square").scene)
    ev.close()
    assert (ev.exp.trial_groups, ev.exp.receptor_elevation, ev.exp.seed, ev.exp.trials) == (3, True, 3, 2)
    assert ev.exp.paired_swaps is paired
    assert ev.generation == 2
    # generation 0 is the seed stage's last population: the same robots, row for row
    with open(dst / "run" / "population.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
    from evolution.episode import genotype_summary
    got = [(r["hidden"], r["links"], r["receptors"]) for r in rows]
    want = [tuple(str(s[k]) for k in ("hidden", "links", "receptors"))
            for s in (genotype_summary(g, seed_stage.network) for g in seed_stage.population)]
    assert got == want and len(got) == 4


def test_a_stage_from_random_networks_starts_from_new_networks_with_the_rules_eyes(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task
    from seeing_rule import GENOTYPE_OPTICS

    src, seed_stage = _source(tmp_path, monkeypatch, 2, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "point", False, False, True, True, False, False))
    dst = tmp_path / "paired-grouped1-scratch-eyes-triangle-not-square-s2"
    assert line.startswith(dst.name)
    ev = Evolution.resume(RunDir(dst / "run"), get_task("triangle-not-square").scene)
    ev.close()
    assert ev.exp.paired_swaps and ev.exp.receptor_elevation
    drawn = curriculum_report.random_networks(2)(seed_stage.population)   # what generation 0 was
    assert all(g.optics == GENOTYPE_OPTICS for g in drawn) and len(drawn) == 4
    nets = [g.network for g in drawn]
    assert len(set(nets)) == 4 and not set(nets) & {g.network for g in seed_stage.population}
    assert [g.network for g in curriculum_report.random_networks(3)(seed_stage.population)] != nets
    from evolution.episode import genotype_summary
    with open(dst / "run" / "population.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
    assert [(r["hidden"], r["links"], r["receptors"]) for r in rows] == [
        tuple(str(s[k]) for k in ("hidden", "links", "receptors")) for s in (genotype_summary(g, ev.network)
                                                                             for g in drawn)]


def test_a_prestage_starts_from_the_tasks_first_population_with_the_rules_eyes_and_seeds_the_task(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task
    from seeing_rule import GENOTYPE_OPTICS

    src, follow = _source(tmp_path, monkeypatch, 5, ["approach-target", "follow-target", "triangle-not-square"])

    line = curriculum_report._prestage((src, ["approach-target"], 2, "triangle-not-square", 3, 8, "point", True, True,
                                        "prestage"))
    pre_dir, task_dir = tmp_path / "paired-prestage-eyes-approach-target-s5", tmp_path / "paired-prestage-eyes-triangle-not-square-s5"
    assert pre_dir.name in line and task_dir.name in line
    pre = Evolution.resume(RunDir(pre_dir / "run"), get_task("approach-target").scene)
    pre.close()
    assert (pre.exp.task, pre.generation, pre.exp.receptor_elevation) == ("approach-target", 2, True)
    task = Evolution.resume(RunDir(task_dir / "run"), get_task("triangle-not-square").scene)
    task.close()
    assert (task.exp.task, task.generation, task.exp.paired_swaps) == ("triangle-not-square", 3, True)
    rec = json.loads((task_dir / "grouped.json").read_text())
    assert rec["seeded_from"] == f"{pre_dir.name}/run" and rec["level_trials"] == 8
    with open(pre_dir / "run" / "population.csv") as f:   # the pre-stage's generation 0: follow-target's robots,
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]   # each given the rule's four receptors
    from evolution.episode import genotype_summary
    given = curriculum_report.given_eyes(follow.population)
    assert [g.network for g in given] == [g.network for g in follow.population]
    assert [(r["hidden"], r["links"], r["receptors"]) for r in rows] == [
        tuple(str(s[k]) for k in ("hidden", "links", "receptors")) for s in (genotype_summary(g, follow.network)
                                                                             for g in given)]
    assert {r["receptors"] for r in rows} == {"4"}
    assert json.loads((pre_dir / "grouped.json").read_text())["seeded_from"].endswith("02-follow-target")
    assert all(g.optics != GENOTYPE_OPTICS for g in follow.population)   # the eyes were not already the rule's


def test_faded_steps_run_in_order_each_in_its_own_room_with_the_shape_stages_experiment(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task
    from seeing_rule import GENOTYPE_OPTICS

    src, follow = _source(tmp_path, monkeypatch, 4, ["approach-target", "follow-target", "triangle-not-square"])
    steps = ["triangle-not-square-50", "triangle-not-square-75"]
    line = curriculum_report._prestage((src, steps, 1, "triangle-not-square", 2, 8, "point", True, True, "fade"))
    dirs = [tmp_path / f"paired-fade-eyes-{s}-s4" for s in [*steps, "triangle-not-square"]]
    assert [line.index(d.name) for d in dirs] == sorted(line.index(d.name) for d in dirs)
    runs = []
    for d, name, gens in zip(dirs, [*steps, "triangle-not-square"], (1, 1, 2)):
        ev = Evolution.resume(RunDir(d / "run"), get_task(name).scene)
        ev.close()
        runs.append(ev)
        assert (ev.exp.task, ev.exp.scene, ev.generation) == (name, get_task(name).scene_name, gens)
        assert ev.exp.paired_swaps and ev.exp.receptor_elevation and ev.exp.trials == 2
    assert [r.exp.scene for r in runs] == ["triangle-dim-square-50", "triangle-dim-square-75", "triangle-square"]
    seeded = [json.loads((d / "grouped.json").read_text())["seeded_from"] for d in dirs]
    assert seeded[0].endswith("02-follow-target") and seeded[1:] == [f"{d.name}/run" for d in dirs[:2]]
    assert all(g.optics == GENOTYPE_OPTICS for g in curriculum_report.given_eyes(follow.population))
    with open(dirs[1] / "run" / "population.csv") as f:   # the second step starts from the first's last robots,
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]   # not given the eyes again
    from evolution.episode import genotype_summary
    assert [(r["hidden"], r["links"], r["receptors"]) for r in rows] == [
        tuple(str(s[k]) for k in ("hidden", "links", "receptors")) for s in (genotype_summary(g, runs[0].network)
                                                                             for g in runs[0].population)]


def test_a_stage_with_the_side_eyes_gives_every_robot_the_side_eyed_rules_six_receptors(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task
    from seeing_rule import SIDE_GENOTYPE_OPTICS

    src, seed_stage = _source(tmp_path, monkeypatch, 6, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "point", False, "side", True, False, False, False))
    dst = tmp_path / "paired-grouped1-side-eyes-triangle-not-square-s6"
    assert line.startswith(dst.name)
    ev = Evolution.resume(RunDir(dst / "run"), get_task("triangle-not-square").scene)
    ev.close()
    assert ev.exp.paired_swaps and ev.exp.receptor_elevation and ev.exp.trial_groups == 1
    given = curriculum_report.given_side_eyes(seed_stage.population)
    assert [g.network for g in given] == [g.network for g in seed_stage.population]
    assert all(g.optics == SIDE_GENOTYPE_OPTICS for g in given)
    with open(dst / "run" / "population.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
    assert {r["receptors"] for r in rows} == {"6"} and len(rows) == 4


def _regrouped(tmp_path, monkeypatch, gens: int, eyes: str, hold: str, name: str):
    """Seed 6's shape stage regrouped (one group, 8 level trials, paired) for ``gens`` generations
    with ``eyes`` and ``hold``; asserts it went to ``tmp_path / name`` and returns the run reopened
    and the seed stage."""
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    src, seed_stage = _source(tmp_path, monkeypatch, 6, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", gens, 1, 8, "point", False, eyes, True, False, hold, False))
    dst = tmp_path / name
    assert line.startswith(dst.name)
    ev = Evolution.resume(RunDir(dst / "run"), get_task("triangle-not-square").scene)
    ev.close()
    return ev, seed_stage


def test_a_stage_with_the_side_eyes_held_keeps_six_receptors_in_every_generation(tmp_path, monkeypatch):
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    ev, _ = _regrouped(tmp_path, monkeypatch, 3, "side", "count", name)
    assert ev.exp.hold_receptor_count and ev.exp.paired_swaps and ev.exp.receptor_elevation
    with open(tmp_path / name / "run" / "population.csv") as f:
        rows = list(csv.DictReader(f))
    assert {r["generation"] for r in rows} == {"0", "1", "2"} and {r["receptors"] for r in rows} == {"6"}


def test_a_stage_with_the_side_eyes_fixed_keeps_the_given_optics_exactly_while_the_networks_evolve(tmp_path, monkeypatch):
    from seeing_rule import SIDE_GENOTYPE_OPTICS

    ev, seed_stage = _regrouped(tmp_path, monkeypatch, 3, "side", "optics",
                                "paired-grouped1-side-eyes-fixed-triangle-not-square-s6")
    assert ev.exp.hold_optics and not ev.exp.hold_receptor_count and ev.exp.paired_swaps
    assert ev.generation == 3 and all(g.optics == SIDE_GENOTYPE_OPTICS for g in ev.population)
    given = curriculum_report.given_side_eyes(seed_stage.population)
    assert [g.network for g in ev.population] != [g.network for g in given]   # the networks moved on


def test_the_side_eyes_turned_half_round_keep_count_and_elevations_and_turn_every_direction_by_180_degrees():
    import math

    from evolution.genotype import decode_optics
    from seeing_rule import SIDE_GENOTYPE_OPTICS

    bits = curriculum_report.turned_half_round(SIDE_GENOTYPE_OPTICS)
    a, b = decode_optics(SIDE_GENOTYPE_OPTICS), decode_optics(bits)
    assert len(bits) == len(SIDE_GENOTYPE_OPTICS) and curriculum_report.turned_half_round(bits) == SIDE_GENOTYPE_OPTICS
    assert (b.acceptance, b.elevations) == (a.acceptance, a.elevations) and len(b.directions) == 6
    for d0, d1 in zip(a.directions, b.directions):
        assert math.isclose(math.cos(d1 - d0), -1.0)              # the opposite way
    assert [round(math.degrees(d), 2) for d in b.directions] == [-168.75, 168.75, -123.75, -123.75, 123.75, 123.75]


def test_a_stage_with_the_side_eyes_behind_gives_every_robot_the_turned_layout_and_its_own_folder(tmp_path, monkeypatch):
    from seeing_rule import SIDE_GENOTYPE_OPTICS

    ev, _ = _regrouped(tmp_path, monkeypatch, 1, "behind", "optics",
                       "paired-grouped1-side-eyes-behind-fixed-triangle-not-square-s6")
    assert ev.exp.hold_optics and ev.exp.receptor_elevation
    behind = curriculum_report.turned_half_round(SIDE_GENOTYPE_OPTICS)
    assert behind != SIDE_GENOTYPE_OPTICS and all(g.optics == behind for g in ev.population)


@pytest.mark.parametrize("share, layout", [(0.97, "behind"), (0.02, "side")])
def test_a_stage_with_the_side_eyes_facing_travel_turns_them_only_for_a_lineage_that_drives_in_reverse(
        tmp_path, monkeypatch, share, layout):
    import travel
    from seeing_rule import SIDE_GENOTYPE_OPTICS

    measured = []
    monkeypatch.setattr(travel, "travel", lambda best: measured.append(best) or share)
    name = "paired-grouped1-side-eyes-travel-fixed-triangle-not-square-s6"
    ev, _ = _regrouped(tmp_path, monkeypatch, 1, "travel", "optics", name)   # fixed, so the layout is still there
    # measured once, on the champion of the stage the population came from
    assert measured == [tmp_path / "tolevel-wander-gantry-s6" / "01-approach-target" / "best.json"]
    assert measured[0].exists()
    want = curriculum_report.turned_half_round(SIDE_GENOTYPE_OPTICS) if layout == "behind" else SIDE_GENOTYPE_OPTICS
    assert all(g.optics == want for g in ev.population)
    rec = json.loads((tmp_path / name / "grouped.json").read_text())
    assert (rec["reverse_share"], rec["layout"]) == (share, layout) and ev.exp.hold_optics


def test_a_regrouped_stage_given_a_longer_budget_continues_from_where_it_stopped(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    ev, _ = _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    first = (tmp_path / name / "run" / "fitness.csv").read_text().splitlines()
    src = tmp_path / "tolevel-wander-gantry-s6"
    line = curriculum_report._regroup((src, "triangle-not-square", 2, 1, 8, "point", False, "side", True, False, "count", False))
    assert line.endswith("2 generations, 0 refused")                      # the same budget: nothing more to run
    line = curriculum_report._regroup((src, "triangle-not-square", 4, 1, 8, "point", False, "side", True, False, "count", False))
    assert "4 generations" in line
    rows = (tmp_path / name / "run" / "fitness.csv").read_text().splitlines()
    assert rows[:len(first)] == first and len(rows) == len(first) + 2    # continued, not begun again
    again = Evolution.resume(RunDir(tmp_path / name / "run"), get_task("triangle-not-square").scene)
    again.close()
    assert again.exp.generations == 4 and again.exp.hold_receptor_count
    assert json.loads((tmp_path / name / "grouped.json").read_text())["generations"] == 4


def test_a_stage_judged_by_the_bound_rule_has_its_own_folder_and_an_old_record_keeps_the_point_rule(
        tmp_path, monkeypatch):
    from types import SimpleNamespace

    src, _ = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "bound", True, False, True, False, False, False))
    dst = tmp_path / "paired-grouped1-elevated-bound-triangle-not-square-s3"
    assert line.startswith(dst.name)
    assert json.loads((dst / "grouped.json").read_text())["level_rule"] == "bound"
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", True, False, True, False, False, False))
    assert line.startswith("paired-grouped1-elevated-onbest-triangle-not-square-s3")
    assert json.loads((tmp_path / line.split(":")[0] / "grouped.json").read_text())["level_rule"] == "best"
    task, ev = SimpleNamespace(level=175.0), SimpleNamespace()
    curriculum_report._set_level(ev, task, {"unconfirmed": 5, "level_trials": 32}, 32)   # a record from before
    assert (ev.level, ev.level_trials, ev.level_rule, ev.level_tries) == (175.0, 32, "point", 5)
    curriculum_report._set_level(ev, task, {"unconfirmed": 2, "level_rule": "bound"}, 128)
    assert (ev.level_trials, ev.level_rule, ev.level_tries) == (128, "bound", 2)


def test_a_stage_on_common_trials_has_its_own_folder_and_scores_its_generation_on_one_draw(tmp_path, monkeypatch):

    src, _ = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       True))
    name = "paired-grouped1-side-eyes-held-common-onbest-triangle-not-square-s3"
    assert line.startswith(name)
    ev = _reopened(tmp_path / name / "run")
    assert ev.exp.common_trials and ev.exp.hold_receptor_count and ev.exp.paired_swaps
    with open(tmp_path / name / "run" / "population.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
    assert len(rows) == ev.exp.population


def test_a_stage_with_a_second_challenge_round_has_its_own_folder_and_the_setting(tmp_path, monkeypatch):

    src, _ = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       False, 40))
    name = "paired-grouped1-side-eyes-held-tworound-onbest-triangle-not-square-s3"
    assert line.startswith(name)
    ev = _reopened(tmp_path / name / "run")
    assert ev.exp.challenge_trials == 40 and not ev.exp.common_trials   # not the stored stage's (its default, 64)


def test_a_stage_without_a_second_round_has_one_whatever_the_stored_stage_made_again_says(tmp_path, monkeypatch):
    """A stored stage made again from its seed takes today's default (64 trials a challenge);
    the committed stored stages ran with one round, and so must an arm regrouped from either."""

    src, _ = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    stored = _reopened(src / "02-triangle-not-square")
    assert stored.exp.challenge_trials == 64
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       True))
    name = "paired-grouped1-side-eyes-held-common-onbest-triangle-not-square-s3"
    assert line.startswith(name)
    ev = _reopened(tmp_path / name / "run")
    assert ev.exp.challenge_trials == 0


def test_an_elevated_stage_runs_as_the_committed_stored_stages_did_not_as_one_made_again_says(tmp_path, monkeypatch):
    """``_elevate`` sets neither setting; a stored stage made again stores today's defaults
    (paired trials, 64 a challenge), and the stage run again from it takes the committed ones."""

    src, _ = _source(tmp_path, monkeypatch, 5, ["approach-target", "triangle-not-square"])
    stored = _reopened(src / "02-triangle-not-square")
    assert (stored.exp.paired_swaps, stored.exp.challenge_trials) == (True, 64)
    line = curriculum_report._elevate((src, "triangle-not-square", 1, False, None, None))
    assert line.startswith("elevated-triangle-not-square-s5")
    ev = _reopened(tmp_path / "elevated-triangle-not-square-s5" / "run")
    assert (ev.exp.paired_swaps, ev.exp.challenge_trials) == (False, 0)
    assert ev.exp.receptor_elevation


def _rows_but_time(path: Path) -> list[dict]:
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def test_a_continued_arm_is_a_copy_that_goes_on_as_the_source_would_have_and_leaves_the_source_as_it_stood(
        tmp_path, monkeypatch):
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    src = tmp_path / name
    rec = json.loads((src / "grouped.json").read_text())
    (src / "grouped.json").write_text(json.dumps(rec | {"unconfirmed": 3}))   # as if it had refused 3 tries
    before = (src / "run" / "fitness.csv").read_text()
    dst = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    line = curriculum_report._continue((src, dst, "triangle-not-square", 4))
    assert line.startswith(dst.name) and "4 generations" in line and line.endswith("3 refused")
    assert (src / "run" / "fitness.csv").read_text() == before                     # the source as it stood
    assert json.loads((src / "grouped.json").read_text())["generations"] == 2
    got = json.loads((dst / "grouped.json").read_text())
    assert got["continued_from"] == {"folder": src.name, "generation": 2} and got["generations"] == 4
    assert got["unconfirmed"] == 3 and got["level_rule"] == rec["level_rule"]
    # the copy's rows are what the source itself gives when it is given the longer budget
    curriculum_report._regroup((tmp_path / "tolevel-wander-gantry-s6", "triangle-not-square", 4, 1, 8, "point", False,
                                "side", True, False, "count", False))
    rows, direct = _rows_but_time(dst / "run" / "fitness.csv"), _rows_but_time(src / "run" / "fitness.csv")
    assert len(rows) == 4 and rows == direct


def test_a_committed_arm_with_its_checkpoints_but_no_population_rows_is_continued_as_it_would_have_gone_on(
        tmp_path, monkeypatch):
    """As committed, a run keeps its checkpoint but not population.csv: the copy goes on as the
    source itself does with all its files, its population rows from the copy on."""
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    src = tmp_path / name
    full = tmp_path / "full"
    shutil.copytree(src, full)
    (src / "run" / "population.csv").unlink()
    dst = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    line = curriculum_report._continue((src, dst, "triangle-not-square", 4))
    assert line.startswith(dst.name) and "4 generations" in line
    assert not (src / "run" / "population.csv").exists()                          # the source as it stood
    other = tmp_path / "paired-grouped1-side-eyes-held-to4b-triangle-not-square-s6"
    curriculum_report._continue((full, other, "triangle-not-square", 4))
    assert _rows_but_time(dst / "run" / "fitness.csv") == _rows_but_time(other / "run" / "fitness.csv")
    with open(dst / "run" / "population.csv") as f:
        gens = sorted({int(r["generation"]) for r in csv.DictReader(f)})
    with open(other / "run" / "population.csv") as f:
        tail = [r for r in csv.DictReader(f) if int(r["generation"]) >= 2]
    assert gens == [2, 3]
    with open(dst / "run" / "population.csv") as f:
        assert list(csv.DictReader(f)) == tail


def test_an_arm_without_checkpoints_is_not_continued_and_nothing_is_made(tmp_path, monkeypatch):
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 1, "side", "count", name)
    src = tmp_path / name
    (src / "run" / "checkpoint.json").unlink()           # as committed: checkpoints are not kept
    dst = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    line = curriculum_report._continue((src, dst, "triangle-not-square", 4))
    assert "not continued" in line and "no checkpoint" in line and not dst.exists()
    with pytest.raises(SystemExit, match="DST must differ"):
        curriculum_report.main(["continue", "paired-grouped1-side-eyes-held", "paired-grouped1-side-eyes-held",
                                "triangle-not-square", "4"])
    with pytest.raises(SystemExit, match="no runs"):
        curriculum_report.main(["continue", "no-such-arm", "x", "triangle-not-square", "4"])


@pytest.mark.parametrize("what", ["continue", "shaped"])
def test_a_seed_that_reached_its_level_without_a_checkpoint_is_copied_into_the_continued_arm_and_not_run(
        tmp_path, monkeypatch, what):
    """As committed before the arms kept their checkpoints: a seed that had reached its level is
    still a seed of an arm continued from it, its record and rows as they stood."""
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 1, "side", "count", name)
    src = tmp_path / name
    (src / "run" / "checkpoint.json").unlink()
    rec = json.loads((src / "grouped.json").read_text())
    (src / "grouped.json").write_text(json.dumps(rec | {"reached_at": 0, "shaped": {"steps": 5}}))
    dst = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    for _ in range(2):   # asked again, the same copy
        if what == "continue":
            line = curriculum_report._continue((src, dst, "triangle-not-square", 4))
        else:
            line = curriculum_report._shaped((src, dst, "triangle-not-square", 4, 5, 1))
        assert line == f"{dst.name}: reached at 0 (copied, not run)"
        got = json.loads((dst / "grouped.json").read_text())
        assert got["continued_from"] == {"folder": src.name, "generation": rec["generations"]}
        assert got["reached_at"] == 0 and got["shaped_before"] == [{"steps": 5}] and "shaped" not in got
        assert (dst / "run" / "fitness.csv").read_text() == (src / "run" / "fitness.csv").read_text()
        assert not (dst / "run" / "checkpoint.json").exists()


def test_a_shaped_continuation_runs_its_first_generations_on_short_trials_then_the_tasks_own_and_resumes_exactly(
        tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    src = tmp_path / name
    source_rows = _rows_but_time(src / "run" / "fitness.csv")
    plain = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    curriculum_report._continue((src, plain, "triangle-not-square", 4))
    whole = tmp_path / "paired-grouped1-side-eyes-held-shaped-triangle-not-square-s6"
    judged = []   # (trial steps, the level the generation was judged at)
    step = Evolution.step

    def recording(self, executor):
        judged.append((self.exp.steps, self.level))
        return step(self, executor)

    monkeypatch.setattr(Evolution, "step", recording)
    line = curriculum_report._shaped((src, whole, "triangle-not-square", 4, 5, 1))
    monkeypatch.setattr(Evolution, "step", step)
    # the level withheld on the short trials (no champion of theirs is put to it), the task's after
    assert judged == [(5, math.inf), (20, get_task("triangle-not-square").level)]
    assert line.startswith(whole.name) and "4 generations" in line
    rec = json.loads((whole / "grouped.json").read_text())
    assert rec["shaped"] == {"steps": 5, "from": 2, "to": 3, "task_steps": 20}
    assert rec["continued_from"] == {"folder": src.name, "generation": 2}
    rows, plain_rows = _rows_but_time(whole / "run" / "fitness.csv"), _rows_but_time(plain / "run" / "fitness.csv")
    assert rows[:2] == source_rows == plain_rows[:2]              # the source's generations, as they were
    # generation 2 on 5-step trials: no trial scores more than 1.2 a step, and not as the plain one did
    assert float(rows[2]["best"]) <= 1.2 * 5 and rows[2] != plain_rows[2] and len(rows) == 4
    ev = Evolution.resume(RunDir(whole / "run"), get_task("triangle-not-square").scene)
    ev.close()
    assert (ev.generation, ev.exp.steps) == (4, 20)               # back on the task's own trials
    # stopped after the short trials and run on, it gives the same rows as in one go
    split = tmp_path / "paired-grouped1-side-eyes-held-shaped2-triangle-not-square-s6"
    curriculum_report._shaped((src, split, "triangle-not-square", 3, 5, 1))
    assert json.loads((split / "grouped.json").read_text())["generations"] == 3
    ev = Evolution.resume(RunDir(split / "run"), get_task("triangle-not-square").scene)
    ev.close()
    assert (ev.generation, ev.exp.steps) == (3, 5)                # stopped on the short trials
    curriculum_report._shaped((src, split, "triangle-not-square", 4, 5, 1))
    assert _rows_but_time(split / "run" / "fitness.csv") == rows
    # a shaped run shaped again from where it stopped runs short trials of its own, its source's kept as history
    again = tmp_path / "paired-grouped1-side-eyes-held-shaped-again-triangle-not-square-s6"
    judged.clear()
    monkeypatch.setattr(Evolution, "step", recording)
    curriculum_report._shaped((whole, again, "triangle-not-square", 6, 5, 1))
    monkeypatch.setattr(Evolution, "step", step)
    rec = json.loads((again / "grouped.json").read_text())
    assert rec["shaped"] == {"steps": 5, "from": 4, "to": 5, "task_steps": 20}
    assert rec["shaped_before"] == [{"steps": 5, "from": 2, "to": 3, "task_steps": 20}]
    assert judged == [(5, math.inf), (20, get_task("triangle-not-square").level)]
    for steps in (20, 0):   # not shorter than the source's 20 steps, or none
        with pytest.raises(SystemExit, match=f"trials of {steps} steps are not shorter than {name}'s own \\(20\\)"):
            curriculum_report._shaped((src, tmp_path / "x", "triangle-not-square", 4, steps, 1))
        assert not (tmp_path / "x").exists()


def test_a_shaped_continuation_with_another_challenge_rule_breeds_the_same_rows_and_records_the_change(
        tmp_path, monkeypatch):
    """``--challenge-trials``: the second challenge round's trials come from a stream of their
    own, so the population is bred as under the source's rule, row for row; the rule is set
    from the copy's first generation, kept on resume, and recorded."""
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    src = tmp_path / name
    scene = get_task("triangle-not-square").scene
    ev = Evolution.resume(RunDir(src / "run"), scene)
    ev.close()
    own = ev.exp.challenge_trials
    other = 0 if own else 64
    same = tmp_path / "paired-grouped1-side-eyes-held-shaped-triangle-not-square-s6"
    curriculum_report._shaped((src, same, "triangle-not-square", 4, 5, 1))
    changed = tmp_path / "paired-grouped1-side-eyes-held-shapedc-triangle-not-square-s6"
    curriculum_report._shaped((src, changed, "triangle-not-square", 3, 5, 1, other))   # stopped, then resumed
    curriculum_report._shaped((src, changed, "triangle-not-square", 4, 5, 1, other))
    assert _rows_but_time(changed / "run" / "fitness.csv") == _rows_but_time(same / "run" / "fitness.csv")
    assert json.loads((changed / "grouped.json").read_text())["challenge_trials"] == {"trials": other, "from": 2}
    assert "challenge_trials" not in json.loads((same / "grouped.json").read_text())
    for d, want in ((same, own), (changed, other)):
        ev = Evolution.resume(RunDir(d / "run"), scene)
        ev.close()
        assert (ev.generation, ev.exp.challenge_trials) == (4, want)
    again = tmp_path / "paired-grouped1-side-eyes-held-shapedc2-triangle-not-square-s6"   # asked for the rule it has
    curriculum_report._shaped((src, again, "triangle-not-square", 4, 5, 1, own))
    assert "challenge_trials" not in json.loads((again / "grouped.json").read_text())
    with pytest.raises(SystemExit, match="--challenge-trials must be >= 0"):
        curriculum_report.main(["shaped", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x4",
                                "x", "triangle-not-square", "4000", "--challenge-trials", "-1"])


def test_a_stage_with_a_larger_population_starts_from_copies_of_the_seed_stages_robots(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from evolution.episode import genotype_summary

    src, seed_stage = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       True, 0, 8))
    name = "paired-grouped1-side-eyes-held-common-pop8-onbest-triangle-not-square-s3"
    assert line.startswith(name)
    ev = _reopened(tmp_path / name / "run")
    assert ev.exp.population == 8 and ev.exp.common_trials and len(ev.population) == 8
    with open(tmp_path / name / "run" / "population.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
    given = curriculum_report.given_side_eyes(seed_stage.population)
    want = [tuple(str(s[k]) for k in ("hidden", "links", "receptors"))
            for s in (genotype_summary(g, seed_stage.network) for g in given)]
    assert [(r["hidden"], r["links"], r["receptors"]) for r in rows] == [w for w in want for _ in range(2)]
    assert curriculum_report.copies(8)(given) == [g for g in given for _ in range(2)]
    with pytest.raises(ValueError, match="not a multiple"):
        curriculum_report.copies(6)(given)
    args = SimpleNamespace(population=6, seeds="3", source="tolevel-wander-gantry", task="triangle-not-square")
    with pytest.raises(SystemExit, match="not a multiple of tolevel-wander-gantry-s3's seed population of 4"):
        curriculum_report.regroup(args)


def test_a_stage_with_another_mutation_rate_has_its_own_folder_and_flips_that_many_bits(tmp_path, monkeypatch):
    src, _ = _source(tmp_path, monkeypatch, 3, ["approach-target", "triangle-not-square"])
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       True, 0, 0, 2.0))
    name = "paired-grouped1-side-eyes-held-common-mut2-onbest-triangle-not-square-s3"
    assert line.startswith(name)
    ev = _reopened(tmp_path / name / "run")
    assert ev.exp.mutation == 2.0 and ev.exp.common_trials
    line = curriculum_report._regroup((src, "triangle-not-square", 1, 1, 8, "best", False, "side", True, False, "count",
                                       True, 0, 0, 0))
    assert _reopened(tmp_path / "paired-grouped1-side-eyes-held-common-onbest-triangle-not-square-s3" / "run"
                     ).exp.mutation == 1.0   # 0: the stored stage's


def test_a_continued_arm_with_another_mutation_rate_breeds_with_it_from_the_copys_first_generation(tmp_path, monkeypatch):
    name = "paired-grouped1-side-eyes-held-triangle-not-square-s6"
    _regrouped(tmp_path, monkeypatch, 2, "side", "count", name)
    src = tmp_path / name
    plain = tmp_path / "paired-grouped1-side-eyes-held-to4-triangle-not-square-s6"
    two = tmp_path / "paired-grouped1-side-eyes-held-mut2-triangle-not-square-s6"
    curriculum_report._continue((src, plain, "triangle-not-square", 4))
    curriculum_report._continue((src, two, "triangle-not-square", 3, 2.0))
    assert json.loads((two / "grouped.json").read_text())["mutation"] == {"bits": 2.0, "from": 2}
    assert _reopened(two / "run").exp.mutation == 2.0 and _reopened(plain / "run").exp.mutation == 1.0
    curriculum_report._continue((two, tmp_path / "x-s6", "triangle-not-square", 3))   # a copy of it keeps it
    assert _reopened(tmp_path / "x-s6" / "run").exp.mutation == 2.0
    line = curriculum_report._continue((src, two, "triangle-not-square", 4, 2.0))      # resumed, budget grown
    assert "4 generations" in line and json.loads((two / "grouped.json").read_text())["mutation"]["from"] == 2
    rows, other = _rows_but_time(two / "run" / "fitness.csv"), _rows_but_time(plain / "run" / "fitness.csv")
    assert rows[:2] == other[:2] and rows[2:] != other[2:]   # the source's generations, then bred otherwise


@pytest.mark.parametrize("what", [["regroup", "triangle-not-square", "5"],
                                  ["continue", "a", "b", "triangle-not-square", "5"],
                                  ["from-champion", "a", "b", "triangle-not-square", "5"]])
def test_a_negative_mutation_rate_is_refused_in_one_line_before_anything_is_made(tmp_path, monkeypatch, what):
    monkeypatch.setattr(curriculum_report, "RUNS", tmp_path)
    with pytest.raises(SystemExit, match=f"^{what[0]}: --mutation must be from 0 to 1e\\+06 .* got -1$"):
        curriculum_report.main(what + ["--mutation", "-1"])
    assert not any(tmp_path.iterdir())
