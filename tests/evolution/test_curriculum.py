"""The curriculum: stopping rules, seeding each task from the last, the record, resume."""

import csv
import json

import pytest

from controller import NetworkParams

from evolution.config import Experiment
from evolution.curriculum import Curriculum
from evolution.executors import LocalExecutor
from evolution.episode import genotype_summary
from evolution.genotype import genotype_from_json
from evolution.rundir import RunError

BASE = Experiment(population=6, trials=1, steps=30, seed=4, record="none")


def test_each_task_stops_at_its_level_or_budget_and_the_record_says_which_and_when(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "face-moving"], BASE, budget=3, levels=[-1.0, 1e9])
    stages = cur.run(LocalExecutor())
    assert stages[0].reached_at == 0 and stages[0].generations == 1   # the level is met at once
    assert stages[1].reached_at is None and stages[1].generations == 3  # the level is out of reach
    assert "reached level" in stages[0].stop_reasons()[0]
    assert "budget 3 spent" in stages[1].stop_reasons()[0]
    record = json.loads((tmp_path / "c" / "curriculum.json").read_text())
    assert [s["task"] for s in record["stages"]] == ["wander", "face-moving"]
    assert record["stages"][0]["reached_at"] == 0 and record["stages"][1]["done"]


def test_each_task_can_have_its_own_budget_and_a_wrong_count_is_refused_before_anything_is_written(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "face-moving"], BASE, budget=[3, 1], levels=[1e9, 1e9])
    stages = cur.run(LocalExecutor())
    assert [s.generations for s in stages] == [3, 1]
    assert "budget 3 spent" in stages[0].stop_reasons()[0] and "budget 1 spent" in stages[1].stop_reasons()[0]
    assert [s.budget for s in Curriculum.load(tmp_path / "c").stages] == [3, 1]
    for bad, match in (([3], "1 budgets for 2 tasks"), ([3, 0], "budgets must be"), ([3, 1.5], "budgets must be")):
        with pytest.raises(RunError, match=match):
            Curriculum.plan(tmp_path / "bad", ["wander", "face-moving"], BASE, budget=bad)
        assert not (tmp_path / "bad").exists()


def test_a_tasks_first_population_is_the_last_population_of_the_task_before(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "approach-mark"], BASE, budget=2)
    cur.run(LocalExecutor())
    handed_on = json.loads(cur.run_dir(0).checkpoint.read_text())["population"]
    rows = [r for r in csv.DictReader((cur.run_dir(1).root / "population.csv").read_text().splitlines())
            if r["generation"] == "0"]
    expected = [genotype_summary(genotype_from_json(g), NetworkParams()) for g in handed_on]
    assert [(int(r["links"]), int(r["hidden"]), float(r["acceptance"])) for r in rows] == \
        [(e["links"], e["hidden"], pytest.approx(e["acceptance"], rel=1e-5)) for e in expected]


def test_a_stopped_curriculum_resumes_at_the_task_under_way(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "face-moving"], BASE, budget=2, levels=[-1.0, 1e9])
    ex = LocalExecutor()

    def stop_in_second_task(i, report):
        if i == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cur.run(ex, on_generation=stop_in_second_task)
    again = Curriculum.load(tmp_path / "c")
    assert again.stages[0].done and not again.stages[1].done
    stages = again.run(ex)
    assert stages[1].generations == 2 and stages[1].done


def test_unknown_tasks_and_a_used_directory_are_refused_before_anything_runs(tmp_path):
    from evolution.tasks import TaskError
    with pytest.raises(TaskError, match="unknown task"):
        Curriculum.plan(tmp_path / "c", ["wander", "fly"], BASE, budget=2)
    assert not (tmp_path / "c").exists()
    (tmp_path / "u").mkdir()
    (tmp_path / "u" / "x").write_text("keep")
    with pytest.raises(RunError, match="not empty"):
        Curriculum.plan(tmp_path / "u", ["wander"], BASE, budget=2)


def _fitness_rows(root):
    """Every stage's fitness.csv without its wall-time column (the only column that may differ)."""
    out = []
    for d in sorted(p for p in root.iterdir() if p.is_dir()):
        rows = list(csv.DictReader((d / "fitness.csv").read_text().splitlines()))
        out.append([{k: v for k, v in r.items() if k != "wall_time"} for r in rows])
    return out


@pytest.mark.parametrize("stop_at", [(0, 1), (1, 0), (2, 1)])
def test_a_curriculum_stopped_at_any_stage_resumes_to_exactly_the_uninterrupted_run(tmp_path, stop_at):
    tasks, levels = ["wander", "approach-mark", "triangle-not-square"], [1e9, 1e9, 1e9]
    base = BASE.replace(genetic_receptors=True, trials=2)
    whole = Curriculum.plan(tmp_path / "whole", tasks, base, budget=3, levels=levels)
    whole.run(LocalExecutor())

    cut = Curriculum.plan(tmp_path / "cut", tasks, base, budget=3, levels=levels)

    def stop(i, report):
        if (i, report.generation) == stop_at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cut.run(LocalExecutor(), on_generation=stop)
    Curriculum.load(tmp_path / "cut").run(LocalExecutor())
    assert _fitness_rows(tmp_path / "cut") == _fitness_rows(tmp_path / "whole")
    last = [json.loads(c.run_dir(2).checkpoint.read_text())["population"] for c in (whole, Curriculum.load(tmp_path / "cut"))]
    assert last[0] == last[1]


def test_a_stage_reaches_its_level_on_its_champions_fresh_trials_not_on_the_luckiest_noisy_fitness(tmp_path):
    base = BASE.replace(trials=2, reevaluate=2, reevaluate_trials=4)
    seen = []
    Curriculum.plan(tmp_path / "probe", ["wander"], base, budget=4, levels=[1e9], level_trials=0).run(
        LocalExecutor(), on_generation=lambda i, r: seen.append((r.best, r.champion_fitness)))
    best, fresh = (list(x) for x in zip(*seen))
    assert all(f is not None for f in fresh)
    level = max(fresh)
    # the same run (same seed) again, with the level at the best fresh fitness it will see
    # (judged on the re-evaluation alone, as a plan made before levels were confirmed)
    cur = Curriculum.plan(tmp_path / "c", ["wander"], base, budget=4, levels=[level], level_trials=0)
    st = cur.run(LocalExecutor())[0]
    assert st.reached_at == next(g for g, f in enumerate(fresh) if f >= level)
    assert st.best_fresh == level and st.best == max(best[:st.reached_at + 1])
    again = Curriculum.load(tmp_path / "c").stages[0]
    assert again.best_fresh == level and again.reached_at == st.reached_at


def test_fresh_fitness_is_the_mean_of_each_group_of_trials_worst():
    from evolution.champions import fresh_fitness
    assert fresh_fitness([5, 1, 7, 3, 2, 8, 9, 4], 4) == 1.5
    assert fresh_fitness([5, 1, 7, 3, 2, 8, 9, 4, 0], 4) == 1.5   # an incomplete group is left out
    assert fresh_fitness([5, 3], 4) == 3.0
    assert fresh_fitness([5, 3], 1) == 4.0


CONFIRM = BASE.replace(seed=8, trials=2, reevaluate=2, reevaluate_trials=4)


def _gen0(tmp_path, level_trials):
    """Generation 0's champion: its re-evaluated fitness and its score on the level's own trials."""
    seen = []
    Curriculum.plan(tmp_path / f"probe{level_trials}", ["wander"], CONFIRM, budget=1, levels=[-1e9],
                    level_trials=level_trials, level_rule="point").run(
        LocalExecutor(), on_generation=lambda i, r: seen.append((r.champion_fitness, r.level_confirmed)))
    return seen[0]


def test_a_level_the_reevaluation_reaches_but_the_levels_own_trials_do_not_is_not_reached(tmp_path):
    fresh, confirmed = _gen0(tmp_path, 8)
    # the champion is the best of 2 on the re-evaluation's 4 trials; with this seed, on 8 trials of its
    # own it scores far less (about 2.5 against 0.08): the winner's curse the level's own trials remove
    assert confirmed is not None and confirmed < fresh
    level = (fresh + confirmed) / 2
    st = Curriculum.plan(tmp_path / "c", ["wander"], CONFIRM, budget=1, levels=[level], level_trials=8,
                         level_rule="point").run(LocalExecutor())[0]
    assert st.reached_at is None and st.unconfirmed == 1 and st.confirmed is None
    assert st.best_fresh == fresh                                  # the re-evaluation is still recorded
    # the same plan judged on the re-evaluation alone reaches it at once
    old = Curriculum.plan(tmp_path / "old", ["wander"], CONFIRM, budget=1, levels=[level], level_trials=0).run(
        LocalExecutor())[0]
    assert old.reached_at == 0 and old.confirmed is None and old.unconfirmed == 0
    record = json.loads((tmp_path / "c" / "curriculum.json").read_text())["stages"][0]
    assert record["level_trials"] == 8 and record["unconfirmed"] == 1


def test_a_confirmed_level_records_the_score_that_confirmed_it(tmp_path):
    fresh, confirmed = _gen0(tmp_path, 8)
    st = Curriculum.plan(tmp_path / "c", ["wander"], CONFIRM, budget=3, levels=[confirmed - 1.0],
                         level_trials=8, level_rule="point").run(LocalExecutor())[0]
    assert st.reached_at == 0 and st.confirmed == confirmed and st.unconfirmed == 0
    assert Curriculum.load(tmp_path / "c").stages[0].confirmed == confirmed
    assert _gen0(tmp_path / "no", 0)[1] is None                    # level_trials 0: never put to them


def test_the_levels_own_trials_leave_the_run_exactly_as_it_would_be_without_them(tmp_path):
    fresh, confirmed = _gen0(tmp_path, 8)
    level = (fresh + confirmed) / 2                                # tried, and refused, in generation 0
    tasks = ["wander", "face-moving"]
    a = Curriculum.plan(tmp_path / "a", tasks, CONFIRM, budget=3, levels=[level, 1e9], level_trials=8,
                        level_rule="point")
    b = Curriculum.plan(tmp_path / "b", tasks, CONFIRM, budget=3, levels=[1e9, 1e9], level_trials=0)
    sa, _ = a.run(LocalExecutor()), b.run(LocalExecutor())
    assert sa[0].unconfirmed >= 1 and sa[0].reached_at is None
    assert _fitness_rows(tmp_path / "a") == _fitness_rows(tmp_path / "b")


def test_a_plans_level_trials_must_be_a_whole_number(tmp_path):
    for bad in (-1, 2.5, True):
        with pytest.raises(RunError, match="level_trials"):
            Curriculum.plan(tmp_path / "c", ["wander"], BASE, budget=1, level_trials=bad)
    assert not (tmp_path / "c").exists()


def test_a_plan_written_before_levels_were_confirmed_loads_as_judged_on_the_reevaluation(tmp_path):
    Curriculum.plan(tmp_path / "c", ["wander"], BASE, budget=1)
    path = tmp_path / "c" / "curriculum.json"
    d = json.loads(path.read_text())
    for st in d["stages"]:
        for k in ("level_trials", "confirmed", "unconfirmed"):
            del st[k]
    path.write_text(json.dumps(d))
    st = Curriculum.load(tmp_path / "c").stages[0]
    assert st.level_trials == 0 and st.confirmed is None and st.unconfirmed == 0
    d["stages"][0]["level_trials"] = "many"
    path.write_text(json.dumps(d))
    with pytest.raises(RunError, match="level_trials"):
        Curriculum.load(tmp_path / "c")


def test_the_champion_a_stage_moves_on_with_is_the_one_its_levels_trials_confirmed(tmp_path, monkeypatch):
    import evolution.loop
    # seed 8's generation-0 champion is picked on a higher re-evaluated mean (4.2) than generation 1's (2.1):
    # without confirmation it stays the run's best. Let the level's trials refuse the first and accept the second.
    def scored(ev, ex, i, g, n, *, rule, tries_before):
        f = 1e9 if g == 1 else -1e9
        return {"fitness": f, "judged": f, "rule": rule, "try": tries_before + 1, "alpha": None, "trials": n}
    monkeypatch.setattr(evolution.loop, "confirm_level", scored)
    st = Curriculum.plan(tmp_path / "c", ["wander"], CONFIRM, budget=4, levels=[-1e6], level_trials=8,
                         level_rule="point").run(LocalExecutor())[0]
    assert (st.reached_at, st.unconfirmed, st.confirmed) == (1, 1, 1e9)
    info = json.loads((tmp_path / "c" / "01-wander" / "best.json").read_text())["info"]
    assert info["generation"] == 1
    assert info["selection"]["level_confirmed"] == {"fitness": 1e9, "judged": 1e9, "rule": "point", "try": 2,
                                                    "alpha": None, "trials": 8, "level": -1e6}
    assert info["score"]["trials"] == 2 * CONFIRM.reevaluate_trials   # stated on trials of its own, as any best
    held = Curriculum.plan(tmp_path / "h", ["wander"], CONFIRM, budget=2, levels=[1e9], level_trials=8,
                           level_rule="point").run(LocalExecutor())[0]  # the same run, never confirmed
    assert held.reached_at is None
    assert json.loads((tmp_path / "h" / "01-wander" / "best.json").read_text())["info"]["generation"] == 0


def test_a_new_plan_judges_by_the_best_rule_on_128_trials_and_an_old_record_on_the_fitness(tmp_path):
    Curriculum.plan(tmp_path / "c", ["wander"], BASE, budget=1)
    path = tmp_path / "c" / "curriculum.json"
    d = json.loads(path.read_text())
    assert (d["stages"][0]["level_rule"], d["stages"][0]["level_trials"]) == ("best", 128)
    del d["stages"][0]["level_rule"]                               # as a record made before the rule
    path.write_text(json.dumps(d))
    assert Curriculum.load(tmp_path / "c").stages[0].level_rule == "point"
    d["stages"][0]["level_rule"] = "lucky"
    path.write_text(json.dumps(d))
    with pytest.raises(RunError, match=r"stages\[0\]: level_rule must be one of point, bound"):
        Curriculum.load(tmp_path / "c")
    with pytest.raises(RunError, match="level_rule must be one of"):
        Curriculum.plan(tmp_path / "bad", ["wander"], BASE, budget=1, level_rule="lucky")
    with pytest.raises(RunError, match=r"the best rule needs level_trials >= 4 \(two groups of 2\), got 2"):
        Curriculum.plan(tmp_path / "bad", ["wander"], CONFIRM, budget=1, level_trials=2)
    assert not (tmp_path / "bad").exists()


def test_a_bound_stage_records_the_bound_that_passed_and_counts_its_tries_across_a_resume(tmp_path, monkeypatch):
    import evolution.loop
    from evolution.champions import confirm_level
    tries = []

    def counted(ev, ex, i, g, n, *, rule, tries_before):
        tries.append(tries_before)
        out = confirm_level(ev, ex, i, g, n, rule=rule, tries_before=tries_before)
        return out if g == 3 else {**out, "judged": -1e12}         # refused until generation 3

    monkeypatch.setattr(evolution.loop, "confirm_level", counted)

    def stop_after_1(i, rep):
        if rep.generation == 1:
            raise KeyboardInterrupt

    cur = Curriculum.plan(tmp_path / "c", ["wander"], CONFIRM, budget=6, levels=[-1e6], level_trials=8,
                          level_rule="bound")
    with pytest.raises(KeyboardInterrupt):
        cur.run(LocalExecutor(), on_generation=stop_after_1)
    st = Curriculum.load(tmp_path / "c").run(LocalExecutor())[0]
    assert tries == [0, 1, 2, 3]                                   # the resumed stage goes on counting
    assert (st.reached_at, st.unconfirmed, st.level_rule) == (3, 3, "bound")
    assert st.judged < st.confirmed                                # a lower bound, below the fitness it bounds
    info = json.loads((tmp_path / "c" / "01-wander" / "best.json").read_text())["info"]
    lc = info["selection"]["level_confirmed"]
    assert (lc["rule"], lc["try"], lc["trials"], lc["judged"]) == ("bound", 4, 8, st.judged)


def test_a_new_plan_gives_challenges_a_second_round_and_an_old_plan_keeps_one(tmp_path):
    Curriculum.plan(tmp_path / "c", ["wander"], BASE, budget=1)
    path = tmp_path / "c" / "curriculum.json"
    d = json.loads(path.read_text())
    assert d["experiment"]["challenge_trials"] == BASE.challenge_trials == 64
    assert Curriculum.load(tmp_path / "c").base.challenge_trials == 64
    del d["experiment"]["challenge_trials"]                        # as a plan made before it
    path.write_text(json.dumps(d))
    assert Curriculum.load(tmp_path / "c").base.challenge_trials == 0
