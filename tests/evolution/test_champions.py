"""Champions re-evaluated: best.json is the best robot on fresh trials and says what it is; resume stays exact."""

import csv
import json
import re

import pytest
from click.testing import CliRunner

from evolution.config import Experiment, stored_experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.cli import cli
from rig.scene import cylinder

EXP = Experiment(fitness="e3", population=10, generations=4, trials=2, steps=80, seed=11, record="none",
                 reevaluate=3, reevaluate_trials=6)


def evolve(root, exp=EXP, stop_at=None):
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start()
    while not ev.done and (stop_at is None or ev.generation < stop_at):
        ev.step(LocalExecutor())
    ev.close()
    return ev


def test_best_json_states_its_reevaluated_score_and_everything_needed_to_score_it_again(tmp_path):
    ev = evolve(tmp_path / "run")
    info = json.loads(ev.run.best.read_text())["info"]
    assert info["what"] == "best re-evaluated individual"
    s = info["score"]
    assert s["trials"] == 2 * EXP.reevaluate_trials and s["ci95"][0] <= s["mean"] <= s["ci95"][1]
    assert s["worst"] <= s["mean"] and s["fitness"] == "e3"
    assert info["selection"]["reevaluated_trials"] == EXP.reevaluate_trials
    assert info["run_seed"] == 11 and info["scene"] == "cylinder" and 0 <= info["generation"] < 4
    assert info["config"]["experiment"] == EXP.to_dict() and info["config"]["scene"]["name"] == "cylinder"
    with open(ev.run.fitness_csv) as f:
        col = [float(r["reevaluated"]) for r in csv.DictReader(f)]
    # the best's picked mean is one generation's; it is the best only if it beat the best before it on
    # common trials (test_a_lucky_champion_…), so not necessarily the column's largest
    assert len(col) == 4 and col[info["generation"]] == pytest.approx(info["selection"]["reevaluated_mean"], rel=1e-5)
    assert info["selection"]["standing"] is not None


def test_without_reevaluation_the_best_is_the_best_noisy_fitness_and_the_column_is_empty(tmp_path):
    ev = evolve(tmp_path / "run", EXP.replace(reevaluate=0))
    info = json.loads(ev.run.best.read_text())["info"]
    with open(ev.run.fitness_csv) as f:
        rows = list(csv.DictReader(f))
    assert info["score"] is None
    assert info["selection"]["noisy_fitness"] == pytest.approx(max(float(r["best"]) for r in rows), rel=1e-5)
    assert {r["reevaluated"] for r in rows} == {""}


def test_a_resumed_run_reevaluates_and_keeps_the_same_best_as_an_uninterrupted_one(tmp_path):
    whole = evolve(tmp_path / "whole")
    evolve(tmp_path / "part", stop_at=2)
    resumed = Evolution.resume(RunDir(tmp_path / "part"), cylinder())
    while not resumed.done:
        resumed.step(LocalExecutor())
    resumed.close()
    assert whole.run.best.read_text() == resumed.run.best.read_text()
    def rows(path):
        with open(path) as f:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]
    assert rows(whole.run.fitness_csv) == rows(resumed.run.fitness_csv)


def test_a_checkpoint_written_before_these_settings_resumes_with_what_it_ran_with():
    old = {k: v for k, v in EXP.to_dict().items()
           if k not in ("crossover_framing", "wall_response", "distance_point", "reevaluate", "pose_grid")}
    exp = stored_experiment(old, "old checkpoint")
    assert (exp.crossover_framing, exp.wall_response, exp.distance_point, exp.reevaluate, exp.pose_grid) == (
        "bit", "mirror", "centre", 0, False)
    assert stored_experiment(EXP.to_dict(), "new") == EXP and EXP.pose_grid


def test_a_run_made_before_the_pose_lattice_resumes_bit_for_bit_without_it(tmp_path):
    """A run whose stored experiment has no ``pose_grid`` ran on float poses: resumed, its next
    generation is the one it would have made, and its jobs carry no lattice."""
    import numpy as np
    old = EXP.replace(pose_grid=False, generations=3, population=8)
    whole = evolve(tmp_path / "whole", old)
    part = Evolution(old, RunDir(tmp_path / "part"), cylinder())
    part.start()
    part.step(LocalExecutor())
    part.close()
    ck = json.loads(part.run.checkpoint.read_text())
    del ck["experiment"]["pose_grid"]                     # as a checkpoint from before the setting
    part.run.checkpoint.write_text(json.dumps(ck))
    resumed = Evolution.resume(part.run, cylinder())
    assert resumed.exp.pose_grid is False and resumed.make_job(np.zeros((8, EXP.trials), np.int64)).pose_grid is False
    while not resumed.done:
        resumed.step(LocalExecutor())
    resumed.close()
    assert whole.run.population_csv.read_text() == resumed.run.population_csv.read_text()


def test_the_reevaluated_best_scores_within_its_stated_interval_when_rig_run_scores_it_on_new_seeds(tmp_path):
    ev = evolve(tmp_path / "run", EXP.replace(generations=5, population=12))
    stated = json.loads(ev.run.best.read_text())["info"]["score"]
    r = CliRunner().invoke(cli, ["run", str(ev.run.best), "--trials", "32", "--seed", "7"])
    assert r.exit_code == 0, r.output
    mean = float(re.search(r"mean: (\S+)", r.output).group(1))
    assert "80 steps" in r.output and "this mean is inside it" in r.output
    assert stated["ci95"][0] <= mean <= stated["ci95"][1]


class Scripted:
    """An executor whose scores are set by the test: ``quality[genotype JSON]`` plus a
    small spread by trial, except that ``lucky`` scores ``luck`` on the re-evaluation's
    jobs (``reevaluate × reevaluate_trials`` episodes). It keeps every job's specs."""

    name = "local"

    def __init__(self, quality, reevaluation, lucky=None, luck=1000.0, lucky_jobs=()):
        self.quality, self.reevaluation, self.lucky, self.luck = quality, reevaluation, lucky, luck
        self.lucky_jobs = {reevaluation, *lucky_jobs}     # the job sizes (episodes) ``lucky`` is lucky in
        self.jobs = []

    def evaluate(self, job, progress=None):
        import numpy as np
        self.jobs.append(job)
        out = []
        for i, t, s in job.specs:
            g = job.genotypes[i]
            lucky = g == self.lucky and len(job.specs) in self.lucky_jobs
            out.append(self.luck if lucky else self.quality.get(g, 0.0) + (t % 4))
        return np.asarray(out, float), []


def _scripted_run(tmp_path, **changes):
    import numpy as np
    from evolution.genotype import genotype_to_json
    exp = EXP.replace(population=6, **changes)
    ev = Evolution(exp, RunDir(tmp_path / "run"), cylinder())
    ev.start()
    pop = [genotype_to_json(g) for g in ev.population]
    return ev, pop, np.zeros(exp.population)


def test_a_lucky_champion_does_not_replace_a_best_that_beats_it_on_common_trials(tmp_path):
    ev, pop, fitness = _scripted_run(tmp_path)
    strong, weak, better = pop[0], pop[1], pop[2]
    ex = Scripted({strong: 50.0, weak: 10.0, better: 80.0}, 3 * EXP.reevaluate_trials, lucky=weak)
    fitness[:] = [5, 0, 0, 4, 4, 0]                              # generation 0: strong is the champion
    ev._update_best(ex, fitness, 0, 0)
    assert ev.best["genotype"] == strong and ev.best["standing"] == pytest.approx(51.5)
    fitness[:] = [0, 5, 0, 4, 4, 0]                              # generation 1: weak, picked on a lucky 1000
    mean, *_ = ev._update_best(ex, fitness, 1, 1)
    assert mean == 1000.0
    challenge = ex.jobs[-1]
    assert len(challenge.specs) == 2 * 2 * EXP.reevaluate_trials and challenge.genotypes[-1] == strong
    assert [s for _, _, s in challenge.specs[:12]] == [s for _, _, s in challenge.specs[12:]]   # common trials
    info = json.loads(ev.run.best.read_text())["info"]
    assert ev.best["genotype"] == strong and info["generation"] == 0     # it lost on them: the best stands
    assert info["selection"]["standing"] == pytest.approx(51.5) and "beat" not in info["selection"]
    fitness[:] = [0, 0, 5, 4, 4, 0]                              # generation 2: better beats it on them
    ev._update_best(ex, fitness, 2, 2)
    info = json.loads(ev.run.best.read_text())["info"]
    assert ev.best["genotype"] == better and info["generation"] == 2
    assert info["selection"]["beat"] == {"mean": 81.5, "best_mean": 51.5, "trials": EXP.challenge_trials}
    first, second, statement = ex.jobs[-3:]                      # stated on trials of its own, not the challenge's
    extra = EXP.challenge_trials - 12                            # the second round, for the first round's winner
    assert len(second.specs) == 2 * extra and second.genotypes[-1] == strong
    assert [s for _, _, s in second.specs[:extra]] == [s for _, _, s in second.specs[extra:]]   # common trials
    assert not {s for *_, s in second.specs} & {s for *_, s in first.specs}
    assert len(statement.specs) == 12 and info["score"]["trials"] == 12 and info["score"]["mean"] == 81.5
    assert not {s for *_, s in statement.specs} & {s for *_, s in first.specs + second.specs}


def test_a_champion_that_wins_the_challenges_first_round_by_luck_loses_the_second(tmp_path):
    for rounds, kept in ((EXP.challenge_trials, "strong"), (0, "weak")):   # 0: one round, as runs before it
        ev, pop, fitness = _scripted_run(tmp_path / str(rounds), challenge_trials=rounds)
        strong, weak = pop[0], pop[1]
        # weak scores 60 where it is lucky: its re-evaluation and the first round (2 × 12 episodes), not the second
        ex = Scripted({strong: 50.0, weak: 10.0}, 3 * EXP.reevaluate_trials, lucky=weak, luck=60.0,
                      lucky_jobs=(2 * 2 * EXP.reevaluate_trials,))
        fitness[:] = [5, 0, 0, 4, 4, 0]
        ev._update_best(ex, fitness, 0, 0)
        fitness[:] = [0, 5, 0, 4, 4, 0]
        ev._update_best(ex, fitness, 1, 1)
        assert ev.best["genotype"] == {"strong": strong, "weak": weak}[kept], rounds
        if rounds:   # the best's standing is its score on all 64 common trials, the champion's too
            assert ev.best["standing"] == pytest.approx(51.5)
            assert len(ex.jobs[-1].specs) == 2 * (rounds - 12)
        else:
            assert ev.best["beat"] == {"mean": 60.0, "best_mean": 51.5, "trials": 12}
    from evolution.config import ConfigError, stored_experiment
    with pytest.raises(ConfigError, match="challenge_trials must be >= 0"):
        EXP.replace(challenge_trials=-1)
    old = {k: v for k, v in EXP.to_dict().items() if k != "challenge_trials"}
    assert stored_experiment(old, "old run").challenge_trials == 0   # runs made before it decided on one round


def test_the_bound_rule_refuses_what_the_point_rule_passes_and_its_bar_rises_with_the_tries(tmp_path):
    import math

    import numpy as np

    from evolution.champions import confirm_level, level_alpha
    from evolution.stats import t_upper
    ev, pop, _ = _scripted_run(tmp_path)
    ex = Scripted({pop[0]: 100.0}, 0)
    point = confirm_level(ev, ex, 0, 5, 16, rule="point")
    worsts = np.array([100.0, 102.0] * 4)                        # trials of 2: scores 100 + t % 4
    assert point["fitness"] == point["judged"] == 101.0 and point["alpha"] is None
    first = confirm_level(ev, ex, 0, 5, 16, rule="bound")
    bar = t_upper(level_alpha(1), 7) * worsts.std(ddof=1) / math.sqrt(8)
    assert first["judged"] == pytest.approx(101.0 - bar) and first["try"] == 1
    assert first["alpha"] == pytest.approx(0.05 * 6 / math.pi ** 2)
    late = confirm_level(ev, ex, 0, 5, 16, rule="bound", tries_before=49)
    assert late["try"] == 50 and late["alpha"] == pytest.approx(first["alpha"] / 2500)
    assert late["judged"] < first["judged"] < 100.5 < point["judged"]       # a level of 100.5: only point passes
    assert sum(level_alpha(k) for k in range(1, 100000)) < 0.05
    with pytest.raises(ValueError, match="at least 2 groups"):
        confirm_level(ev, ex, 0, 5, 3, rule="bound")


class Patterned:
    """An executor scoring each genotype by trial index: ``score[genotype JSON](t)``."""

    name = "local"

    def __init__(self, score, default=lambda t: 0.0):
        self.score, self.default, self.jobs = score, default, []

    def evaluate(self, job, progress=None):
        import numpy as np
        self.jobs.append(job)
        s = [self.score.get(job.genotypes[i], self.default)(t) for i, t, _ in job.specs]
        return np.asarray(s, float), ([] if job.record else None)


@pytest.mark.parametrize("rule", ["bound", "best"])
def test_the_best_rule_keeps_the_best_on_the_levels_scale_and_tries_the_level_only_on_a_new_best(tmp_path, rule):
    ev, pop, fitness = _scripted_run(tmp_path)
    steady, spiky = pop[0], pop[1]                    # trials of 2: the level's scale is the mean worst of each 2
    ex = Patterned({steady: lambda t: 40.0, spiky: lambda t: 70.0 if t % 2 == 0 else 35.0})
    ev.level, ev.level_trials, ev.level_rule = 30.0, 16, rule
    fitness[:] = [5, 5, 0, 4, 0, 0]
    for g in range(3):                                          # the same champions three generations running
        ev._update_best(ex, fitness, 0, g)
    info = json.loads(ev.run.best.read_text())["info"]
    level_jobs = [j for j in ex.jobs if len(j.specs) == 16]
    assert len(level_jobs) == ev.level_tries
    if rule == "best":
        # chosen on the worst of each pair (40 against 35), not the mean (40 against 52.5), and put
        # to the level once, when it became the best
        assert ev.best["genotype"] == steady and ev.best["standing"] == 40.0 and ev.level_tries == 1
        assert info["selection"]["level_confirmed"]["rule"] == "best"
        assert info["selection"]["standing_on"] == "worst_of_trials"
        assert info["selection"]["level_confirmed"]["judged"] == 40.0 and info["score"]["worst_of_trials"] == 40.0
    else:
        # the mean picks the spiky one, and every generation it is put to the level again
        assert ev.best["genotype"] == spiky and ev.level_tries == 3
        assert info["selection"]["level_confirmed"]["try"] == 3 and info["score"]["worst_of_trials"] == 35.0


def test_under_the_best_rule_a_champion_at_the_level_that_is_not_put_to_it_does_not_reach_it(tmp_path):
    import math
    ev, pop, _ = _scripted_run(tmp_path)
    ex = Patterned({}, default=lambda t: 40.0)                   # every robot alike: one best, then no new one
    ev.level, ev.level_trials, ev.level_rule = 30.0, 16, "best"
    first = ev.step(ex)
    assert first.level_confirmed == 40.0 and first.level_fitness == 40.0   # the first best, put to the level
    second = ev.step(ex)
    assert second.champion_fitness == 40.0 and second.level_confirmed is None   # at the level, but not a new best
    assert second.level_fitness == -math.inf and ev.level_tries == 1
