"""The generation loop end to end on the sim: improvement, resume, executors agree."""

import csv
import json

import numpy as np
import pytest

from evolution.config import ConfigError, Experiment
from evolution.executors import LocalExecutor, ProcessExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir, RunError
from rig.interface import ToytownError
from rig.record import read_episodes
from rig.scene import cylinder

SMALL = Experiment(fitness="e1", population=12, generations=3, trials=2, steps=60, seed=5, initial_genes=24)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def scores(path):
    """fitness.csv without its wall-time column."""
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows(path)]


class Recording(LocalExecutor):
    """The local executor, keeping each job with the trial scores it gave."""

    def __init__(self):
        super().__init__()
        self.calls = []

    def evaluate(self, job, progress=None, on_chunk=None):
        out = super().evaluate(job, progress, on_chunk)
        self.calls.append((job, np.asarray(out[0])))
        return out


def evolve(root, exp=SMALL, executor=None, generations=None):
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start()
    ex = executor or LocalExecutor()
    while not ev.done and (generations is None or ev.generation < generations):
        ev.step(ex)
    ev.close()
    return ev


def test_a_short_e1_run_improves_mean_fitness_over_generation_0(tmp_path):
    exp = Experiment(fitness="e1", population=30, generations=8, trials=2, steps=150, seed=3, initial_genes=24,
                     record="none")
    evolve(tmp_path / "run", exp)
    f = rows(tmp_path / "run" / "fitness.csv")
    assert len(f) == 8
    assert float(f[-1]["mean"]) > float(f[0]["mean"]) * 1.5


def test_the_run_directory_holds_config_rows_checkpoint_best_and_episodes(tmp_path):
    ev = evolve(tmp_path / "run")
    run = ev.run
    assert run.config.read_text().startswith("#")
    assert [int(r["generation"]) for r in rows(run.fitness_csv)] == [0, 1, 2]
    assert len(rows(run.population_csv)) == 3 * SMALL.population
    assert json.loads(run.best.read_text())["format"].startswith("toytown-genotype/")
    assert json.loads(run.checkpoint.read_text())["generation"] == 3
    episodes = list(read_episodes(run.episode_file(1)))
    assert len(episodes) == SMALL.population * SMALL.trials
    assert all(len(e.poses) == SMALL.steps + 1 for e in episodes)


def test_a_resumed_run_equals_the_uninterrupted_one_bit_for_bit(tmp_path):
    whole = evolve(tmp_path / "whole")
    part = evolve(tmp_path / "part", generations=1)
    # simulate a crash in generation 1: rows and a half-written episode file left behind
    part.run.append_rows(part.run.fitness_csv, [[1, 9, 9, 9, 9, 0, 0, 0, 0, 0, 0]])
    part.run.episode_file(1).write_bytes(b"\x89MCAP0\r\n garbage")
    resumed = Evolution.resume(RunDir(tmp_path / "part"), cylinder(), SMALL)
    assert resumed.generation == 1
    ex = LocalExecutor()
    while not resumed.done:
        resumed.step(ex)
    resumed.close()
    assert scores(whole.run.fitness_csv) == scores(resumed.run.fitness_csv)
    assert (tmp_path / "whole" / "population.csv").read_text() == (tmp_path / "part" / "population.csv").read_text()
    assert whole.run.checkpoint.read_text() == resumed.run.checkpoint.read_text()
    ea = [e.poses for e in read_episodes(whole.run.episode_file(2))]
    eb = [e.poses for e in read_episodes(resumed.run.episode_file(2))]
    assert all(np.array_equal(x, y) for x, y in zip(ea, eb)) and len(ea) == len(eb)


def test_resume_refuses_a_changed_config_unless_allowed(tmp_path):
    evolve(tmp_path / "run", generations=1)
    with pytest.raises(ConfigError, match="changed config.*steps"):
        Evolution.resume(RunDir(tmp_path / "run"), cylinder(), SMALL.replace(steps=99))
    ev = Evolution.resume(RunDir(tmp_path / "run"), cylinder(), SMALL.replace(generations=5))
    assert ev.exp.generations == 5
    ev = Evolution.resume(RunDir(tmp_path / "run"), cylinder(), SMALL.replace(steps=99), allow_changes=True)
    assert ev.exp.steps == 99


def test_a_new_run_refuses_a_non_empty_directory_and_resume_needs_a_checkpoint(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("mine")
    with pytest.raises(RunError, match="not empty"):
        Evolution(SMALL, RunDir(tmp_path / "x"), cylinder()).start()
    assert (tmp_path / "x" / "keep.txt").read_text() == "mine"
    with pytest.raises(RunError, match="no checkpoint"):
        Evolution.resume(RunDir(tmp_path / "x"), cylinder())


def test_the_process_executor_gives_the_local_executors_fitness(tmp_path):
    local = evolve(tmp_path / "local", SMALL.replace(record="none"))
    pool = ProcessExecutor(2)
    try:
        proc = evolve(tmp_path / "proc", SMALL.replace(record="none"), executor=pool)
    finally:
        pool.close()
    assert scores(local.run.fitness_csv) == scores(proc.run.fitness_csv)
    assert local.run.population_csv.read_text() == proc.run.population_csv.read_text()
    assert local.run.checkpoint.read_text() == proc.run.checkpoint.read_text()


def test_a_run_with_the_genetic_receptor_count_evolves_counts_other_than_two(tmp_path):
    exp = SMALL.replace(genetic_receptors=True, generations=2, record="none")
    ev = evolve(tmp_path / "run", exp)
    counts = {int(r["receptors"]) for r in rows(ev.run.population_csv)}
    assert counts - {2}
    assert all(1 <= c <= 6 for c in counts)


def test_a_failed_episode_write_surfaces_as_one_error_and_holds_back_its_checkpoint(tmp_path):
    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder())
    ev.start()
    ev.step(LocalExecutor())
    ev.close()
    (tmp_path / "run" / "episodes").rename(tmp_path / "run" / "moved")
    (tmp_path / "run" / "episodes").write_text("not a directory")
    ev.step(LocalExecutor())
    with pytest.raises(ToytownError, match="cannot write episodes"):
        ev.close()
    # the checkpoint queued behind the failed write was not written: it still says generation 1
    assert json.loads((tmp_path / "run" / "checkpoint.json").read_text())["generation"] == 1


def test_a_link_cost_lowers_every_trial_score_by_the_cost_times_the_links(tmp_path):
    from evolution.episode import EpisodeSpec, run_batch
    from evolution.genotype import random_genotype
    from controller import NetworkParams
    from rig.interface import RobotParams
    from sim import SimRig

    rng = np.random.default_rng(2)
    genotypes = [random_genotype(rng, genes=30) for _ in range(3)]
    specs = [EpisodeSpec(i, 0, 100 + i) for i in range(3)]
    kw = dict(steps=40, fitness="e1", robot=RobotParams(), network=NetworkParams(), record=False)
    plain = run_batch(SimRig(3), cylinder(), genotypes, specs, **kw).scores
    costly = run_batch(SimRig(3), cylinder(), genotypes, specs, link_cost=0.01, **kw).scores
    links = np.array([g.decode()[0].n_links for g in genotypes])
    assert np.allclose(plain - costly, 0.01 * links) and links.min() > 0


@pytest.mark.parametrize("damage, message", [
    (lambda d: d.pop("rng"), "'rng' missing"),
    (lambda d: d.update(rng={"bit_generator": "MT19937"}), "bad RNG state"),
    (lambda d: d.update(generation="two"), "'generation' missing or not a int"),
])
def test_a_damaged_checkpoint_is_refused_in_one_line(tmp_path, damage, message):
    evolve(tmp_path / "run", generations=1)
    path = tmp_path / "run" / "checkpoint.json"
    d = json.loads(path.read_text())
    damage(d)
    path.write_text(json.dumps(d))
    with pytest.raises(RunError, match=message):
        Evolution.resume(RunDir(tmp_path / "run"), cylinder(), SMALL)


def test_a_resumed_run_keeps_the_scene_it_began_in(tmp_path):
    from rig.scene import Arena, Scene
    evolve(tmp_path / "run", generations=1)
    other = Scene("elsewhere", Arena("circle", radius=1.5), 0.5)
    ev = Evolution.resume(RunDir(tmp_path / "run"), other, SMALL)
    assert ev.scene == cylinder()


def test_run_files_are_readable_like_any_other_file(tmp_path):
    import os
    ev = evolve(tmp_path / "run", generations=1)
    umask = os.umask(0)
    os.umask(umask)
    assert (ev.run.checkpoint.stat().st_mode & 0o777) == 0o666 & ~umask


def _shape_stage(root, seeds, **optics):
    """A 3-generation triangle-not-square stage seeded from ``seeds``: it must start from
    the same robots, whatever optics format the stage converts them to; returns the finished
    run and its recorded episodes with their decoded optics."""
    from evolution.genotype import OPTICS_LENGTHS, genotype_from_json
    from evolution.tasks import get_task

    task = get_task("triangle-not-square")
    exp = SMALL.replace(genetic_receptors=True, task=task.name, scene=task.scene_name, generations=3, record="all",
                        reevaluate=1, reevaluate_trials=2, **optics)
    ev = Evolution(exp, RunDir(root), task.scene, backend_options=task.backend_options)
    ev.start(population=seeds)
    assert [g.decode_optics() for g in ev.population] == [g.decode_optics() for g in seeds]
    lengths = {len(g.optics) for g in ev.population}
    while not ev.done:
        ev.step(LocalExecutor())
    ev.close()
    episodes = [ep for g in range(3) for ep in read_episodes(ev.run.episode_file(g))]
    decoded = [genotype_from_json(ep.meta.genotype).decode_optics() for ep in episodes]
    return ev, exp, [OPTICS_LENGTHS[n] for n in lengths], list(zip(episodes, decoded))


def _format_2(n):
    from evolution.genotype import random_genotype
    rng = np.random.default_rng(8)
    return [random_genotype(rng, genes=24, genetic_receptors=True) for _ in range(n)]


def test_a_run_with_receptor_elevations_evolves_tilted_eyes_records_them_and_resumes_exactly(tmp_path):
    from evolution.tasks import get_task

    seeds = _format_2(SMALL.population)            # format-2 robots, as a curriculum stage is seeded
    whole, exp, formats, episodes = _shape_stage(tmp_path / "whole", seeds, receptor_elevation=True, mutation=4.0)
    assert formats == ["toytown-genotype/3"]
    assert any(ep.meta.elevations for ep, _ in episodes)          # mutation tilted some eyes by generation 2
    assert all(ep.meta.elevations == o.elevations for ep, o in episodes)

    task = get_task(exp.task)
    cut = Evolution(exp, RunDir(tmp_path / "cut"), task.scene, backend_options=task.backend_options)
    cut.start(population=seeds)
    cut.step(LocalExecutor())
    cut.close()
    again = Evolution.resume(RunDir(tmp_path / "cut"), task.scene)
    while not again.done:
        again.step(LocalExecutor())
    again.close()
    assert scores(again.run.fitness_csv) == scores(whole.run.fitness_csv)
    assert again.run.checkpoint.read_text() == whole.run.checkpoint.read_text()


def test_receptor_elevation_needs_the_genetic_receptors_and_own_widths_need_elevation():
    with pytest.raises(ConfigError, match="needs genetic_receptors"):
        SMALL.replace(receptor_elevation=True)
    with pytest.raises(ConfigError, match="needs receptor_elevation"):
        SMALL.replace(genetic_receptors=True, receptor_acceptance=True)


def test_a_stage_with_own_receptor_widths_starts_from_format_2_robots_unchanged_and_evolves_the_widths(tmp_path):
    _, _, formats, episodes = _shape_stage(tmp_path / "run", _format_2(SMALL.population), receptor_elevation=True,
                                           receptor_acceptance=True, mutation=4.0)
    assert formats == ["toytown-genotype/4"]
    assert any(ep.meta.acceptances for ep, _ in episodes)
    assert all((ep.meta.acceptances, ep.meta.elevations) == (o.acceptances, o.elevations) for ep, o in episodes)


def _receptor_counts(hold, root):
    """The receptor count of every individual of a 4-generation run from six-eyed robots (mutation
    16 bits a genotype), with the count held or not."""
    from evolution.genotype import COUNT_FIELD, Genotype

    six = [Genotype(g.network, g.optics[:COUNT_FIELD.start] + "101" + g.optics[COUNT_FIELD.stop:], g.blind, g.framing)
           for g in _format_2(SMALL.population)]
    exp = SMALL.replace(genetic_receptors=True, hold_receptor_count=hold, generations=4, mutation=16.0, record="none",
                        reevaluate=0)
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start(population=six)
    assert {len(g.decode_optics().directions) for g in ev.population} == {6}
    while not ev.done:
        ev.step(LocalExecutor())
    ev.close()
    return [int(r["receptors"]) for r in rows(root / "population.csv")], ev


def test_a_held_receptor_count_stays_what_the_population_started_with_while_the_directions_evolve(tmp_path):
    held, ev = _receptor_counts(True, tmp_path / "held")
    free, _ = _receptor_counts(False, tmp_path / "free")
    assert len(held) == 4 * SMALL.population and set(held) == {6}
    assert set(free) != {6}                                      # the same run without the hold sheds eyes
    assert len({g.decode_optics().directions for g in ev.population}) > 1   # the directions still mutate
    with pytest.raises(ConfigError, match="hold_receptor_count .* needs genetic_receptors"):
        SMALL.replace(hold_receptor_count=True)


def test_trial_groups_score_each_individual_on_that_many_groups_and_take_the_mean_of_their_worsts(tmp_path):
    from evolution.fitness import grouped_worst

    exp = SMALL.replace(generations=1, trials=2, trial_groups=3, reevaluate=0)
    ex = Recording()
    evolve(tmp_path / "g", exp, ex)
    job, got = ex.calls[0]
    assert len(job.specs) == exp.population * 6 and sorted({t for _, t, _ in job.specs}) == list(range(6))
    want = grouped_worst(got.reshape(exp.population, 6), 2)
    fit = [float(r["fitness"]) for r in rows(tmp_path / "g" / "population.csv")]
    assert np.allclose(fit, want, rtol=1e-5)
    assert not np.allclose(fit, got.reshape(exp.population, 6).min(axis=1), rtol=1e-5)  # not the worst of all six
    with pytest.raises(ConfigError, match="trial_groups must be at least 1"):
        SMALL.replace(trial_groups=0)
    from evolution.config import stored_experiment
    old = {k: v for k, v in SMALL.to_dict().items() if k != "trial_groups"}
    assert stored_experiment(old, "old run").trial_groups == 1  # runs made before it ran with one group


def test_common_trials_score_every_individual_of_a_generation_on_the_same_trials(tmp_path):
    from evolution.config import stored_experiment

    def first_generation(exp, name):
        ev = Evolution(exp, RunDir(tmp_path / name), cylinder())
        ev.start()
        ev.population = [ev.population[0]] * exp.population   # clones: only their trials can tell them apart
        ex = Recording()
        ev.step(ex)
        ev.close()
        job, got = ex.calls[0]
        seeds = np.array([s for _, _, s in job.specs]).reshape(exp.population, exp.trials)
        return seeds, got.reshape(exp.population, exp.trials)

    exp = SMALL.replace(generations=1, reevaluate=0, record="none")
    seeds, got = first_generation(exp.replace(common_trials=True), "common")
    assert (seeds == seeds[0]).all() and len(set(seeds[0])) == exp.trials   # one draw, a seed per trial
    assert (got == got[0]).all()                  # the same trials, so the clones score alike, trial by trial
    own_seeds, own = first_generation(exp, "own")
    assert len(set(own_seeds.ravel())) == exp.population * exp.trials and not (own == own[0]).all()
    old = {k: v for k, v in SMALL.to_dict().items() if k != "common_trials"}
    assert stored_experiment(old, "old run").common_trials is False   # runs made before it drew their own
