"""The generation loop: evaluate, record, report, breed, checkpoint — and resume.

``ask``/``tell`` in spirit (evosax, pycma): the loop owns the bookkeeping (best so far,
generation count, NaN as worst, files), the operators are the small pure functions of
``evolution.saga`` and ``evolution.breeding``. One generation:

1. draw an episode seed for every (individual, trial) from the run's RNG;
2. evaluate every episode (one batch, or shares across workers) and score each
   individual by its worst trial;
3. re-evaluate the ``reevaluate`` best by noisy fitness on fresh trials (seeds drawn
   next from the run's RNG) and keep as ``best.json`` the best one on fresh trials: a
   champion replaces it when it beats it on common trials (``evolution.champions``);
   write the generation's episodes (``episodes/gen-NNNN.mcap``), its rows of
   ``fitness.csv`` and ``population.csv``;
4. breed the next population and write the checkpoint atomically.

Writing the episodes (3) and then the checkpoint (4) is handed to a writer thread
that runs while the next generation is evaluated; on a generation of the default size the
thread passes the work (encoding, compression, MCAP) on to a writer process, so it runs on
another core instead of taking the GIL from the evaluation (``evolution.writer``). The
checkpoint is written only once every episode of its generation is on disk, so a stop at
any point keeps the checkpoint of the last whole generation with all its episodes, and
resuming restores the population and the RNG state, so the run continues exactly as an
uninterrupted one with the same seed would. ``flush`` waits for the queued writes
(``run_all`` and the CLI call it; so does the next ``step``); ``close`` also stops the
writer process.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable

import numpy as np

from controller import NetworkParams
from evolution.breeding import next_generation
from evolution.champions import (BEST_STREAM, CHALLENGE_STREAM, best_file_info, challenge, confirm, confirm_level,
                                 reevaluate, stream_seeds)
from evolution.config import ConfigError, Experiment, dump_toml, stored_experiment
from evolution.episode import genotype_summary
from evolution.executors import Job
from evolution.fitness import grouped_worst
from evolution.floatpath import DISABLE_ENV, differences, float_path
from evolution.genotype import genotype_from_json, genotype_to_json, random_genotype, with_acceptances, with_elevations
from evolution.rundir import RunDir, RunError, atomic_write
from evolution.writer import PROCESS_MIN_STEPS, WriterProcess, robot_steps, write_generation
from rig.interface import RobotParams
from rig.record import GenerationWriter, unpack
from rig.scene import Scene

log = logging.getLogger(__name__)


@dataclass
class GenerationReport:
    generation: int
    best: float
    median: float
    worst: float
    mean: float
    best_individual: int
    summary: dict            # α, β, hidden units, links of the generation's best
    wall_time: float
    episodes_file: str | None
    best_episode: object | None = None   # the best individual's worst trial, if recorded
    champion_mean: float | None = None    # the re-evaluated champion's mean trial score (None: no re-evaluation)
    champion_fitness: float | None = None  # its worst-of-trials on the fresh trials (evolution.champions.fresh_fitness)
    level_confirmed: float | None = None  # its fitness on the level's own trials, when it was put to them
    level_judged: float | None = None     # what its level was compared with (champions.confirm_level's rule)
    confirms_level: bool = False          # the run puts champions to a level's own trials (Evolution.level_trials)

    @property
    def level_fitness(self) -> float:
        """What a level is judged on (``evolution.curriculum``): when the champion was put
        to the level's own fresh trials (``Evolution.level``), the value its rule compares
        (``champions.confirm_level``: the fitness there, or its lower bound), else its
        fitness on the re-evaluation's fresh trials, or the best noisy fitness when the run
        re-evaluates no champions. A run that confirms its level and did not put this
        generation's champion to it (under the ``best`` rule, a champion that is not a new
        best at the level) does not reach it: -inf."""
        if self.level_judged is not None:
            return self.level_judged
        if self.level_confirmed is not None:
            return self.level_confirmed
        if self.confirms_level:
            return -math.inf
        return self.best if self.champion_fitness is None else self.champion_fitness


def _rng_state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def _restore_rng(state: dict) -> np.random.Generator:
    bg = np.random.PCG64()
    bg.state = state
    return np.random.Generator(bg)


WRITERS = ("auto", "thread", "process")


class Evolution:
    """A run of the SAGA generation loop in a run directory.

    ``writer``: where a generation's episodes are written while the next one is evaluated —
    ``"auto"`` (the default) in the writer process from ``PROCESS_MIN_STEPS`` robot-steps a
    generation and in the writer thread below that, or always in the ``"thread"`` or the
    ``"process"`` (``evolution.writer``); the files are the same bit for bit."""

    def __init__(self, exp: Experiment, run: RunDir, scene: Scene, *, robot: RobotParams | None = None,
                 network: NetworkParams | None = None, backend_options: dict | None = None,
                 writer: str = "auto"):
        if writer not in WRITERS:
            raise ValueError(f"writer must be one of {', '.join(WRITERS)}, got {writer!r}")
        self.exp = exp
        self.run = run
        self.scene = scene
        self.robot = robot or RobotParams()
        self.network = network or NetworkParams()
        self.backend_options = backend_options or {}
        self.generation = 0
        # a level to confirm (set by evolution.curriculum): a champion whose re-evaluated
        # fitness reaches ``level`` is scored on ``level_trials`` more fresh trials of its own
        # and judged by ``level_rule``, this being try ``level_tries`` + 1 (the caller sets
        # it from the stage's refusals on a resume; champions.confirm_level)
        self.level: float | None = None
        self.level_trials = 0
        self.level_rule = "point"
        self.level_tries = 0
        self.population: list = []
        self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(exp.seed)))
        self.best: dict | None = None
        self.writer = writer
        self._thread: ThreadPoolExecutor | None = None
        self._process: WriterProcess | None = None
        self._process_cpu = 0.0   # CPU seconds of writer processes already stopped
        self._prepared = None     # the episode file whose episodes the writer process holds
        self._pending: list[Future] = []

    # ---------------------------------------------------------------- start / resume

    def config_tables(self) -> dict:
        return {
            "experiment": self.exp.to_dict(),
            "robot": dict(self.robot.__dict__),
            "network": dict(self.network.__dict__),
        }

    def start(self, population: list | None = None) -> None:
        """Create the run directory and generation 0: random genotypes, or ``population``
        (an earlier task's, when a curriculum seeds this one from it)."""
        if population is not None:
            if len(population) != self.exp.population:
                raise RunError(f"a seed population of {len(population)} for a population of {self.exp.population}")
            # a stage that places its receptors on the panorama starts from the earlier
            # task's robots as they were, every receptor horizontal (evolution.genotype)
            convert = (with_acceptances if self.exp.receptor_acceptance
                       else with_elevations if self.exp.receptor_elevation else None)
            self.population = [convert(g) if convert else g for g in population]
        else:
            self.population = [random_genotype(self.rng, blind=self.exp.blind, genes=self.exp.initial_genes,
                                               genetic_receptors=self.exp.genetic_receptors,
                                               receptor_elevation=self.exp.receptor_elevation,
                                               receptor_acceptance=self.exp.receptor_acceptance)
                               for _ in range(self.exp.population)]
        self.run.lock()  # one writer per run: a second rig is refused, naming this one
        try:
            self.run.create()
            atomic_write(self.run.config, dump_toml(self.config_tables(), "toytown run: the resolved experiment"))
            self._checkpoint()
        except BaseException:
            self.run.unlock()
            raise

    @classmethod
    def resume(cls, run: RunDir, scene: Scene, requested: Experiment | None = None, *, allow_changes: bool = False,
               **kw) -> "Evolution":
        """Reopen a run at its last checkpoint; a changed config is refused unless allowed.

        ``generations`` may always grow (continuing a run for longer is the point).
        """
        run.lock()  # before anything is read or cut back: one writer per run
        try:
            return cls._resume(run, scene, requested, allow_changes=allow_changes, **kw)
        except BaseException:
            run.unlock()
            raise

    @classmethod
    def _resume(cls, run: RunDir, scene: Scene, requested: Experiment | None, *, allow_changes: bool,
                **kw) -> "Evolution":
        state = run.read_checkpoint()
        stored = stored_experiment(state["experiment"], str(run.checkpoint))
        exp = stored
        if requested is not None:
            diff = {k: (v, getattr(requested, k)) for k, v in stored.to_dict().items()
                    if k != "generations" and getattr(requested, k) != v}
            if diff and not allow_changes:
                what = ", ".join(f"{k} {a!r} -> {b!r}" for k, (a, b) in diff.items())
                raise ConfigError(f"{run.root}: resuming with a changed config ({what}); "
                                  "pass --allow-config-change to accept it")
            exp = requested
        if isinstance(state.get("scene"), dict):
            # the scene the run began in, kept in the run: a scene file edited or moved since
            # cannot change a resumed run
            from rig.scene import scene_from_dict
            stored_scene = scene_from_dict(state["scene"], f"{run.checkpoint} scene")
            if stored_scene != scene:
                log.warning("%s: resuming in the scene stored with the run, not the one given", run.root)
            scene = stored_scene
        changed = differences(state.get("float_path"), float_path())
        if changed:   # the run goes on, but may no longer be the one its seed gave on the earlier path
            log.warning("%s: checkpoint written on another floating-point path (%s): from here the run may "
                        "drift from what the same seed gave there (%s can select numpy's loops: "
                        "evolution.floatpath)", run.root, ", ".join(changed), DISABLE_ENV)
        ev = cls(exp, run, scene, **kw)
        ev.generation = int(state["generation"])
        ev.population = [genotype_from_json(g, f"{run.checkpoint} population[{i}]") for i, g in enumerate(state["population"])]
        if len(ev.population) != exp.population:
            raise RunError(f"{run.root}: checkpoint holds {len(ev.population)} individuals, config says {exp.population}")
        try:
            ev.rng = _restore_rng(state["rng"])
        except (KeyError, TypeError, ValueError) as e:
            raise RunError(f"{run.checkpoint}: damaged checkpoint: bad RNG state ({e})") from None
        ev.best = state.get("best")
        run.truncate_from(ev.generation)
        if ev.exp != stored:
            atomic_write(run.config, dump_toml(ev.config_tables(), "toytown run: the resolved experiment"))
        return ev

    def _checkpoint_state(self) -> dict:
        # a deep copy (through JSON) so the writer thread sees this moment, not a later one
        return json.loads(json.dumps({
            "generation": self.generation,
            "experiment": self.exp.to_dict(),
            "population": [genotype_to_json(g) for g in self.population],
            "rng": _rng_state(self.rng),
            "best": self.best,
            "scene": self.scene.to_dict(),
            "float_path": float_path(),
        }))

    def _checkpoint(self) -> None:
        self.run.write_checkpoint(self._checkpoint_state())

    # ---------------------------------------------------------------- the writer

    def _prepare_generation(self, path, episodes: list, show, partial) -> None:
        """A large generation's episodes go to the writer process as soon as their fitness is
        known (started now if need be): it encodes them while the champions are re-evaluated
        and the next population bred. Small generations and the gantry's (``partial``) are
        left to the writer thread (``_queue_generation``)."""
        self._prepared = None
        if partial is not None or self.writer == "thread" or (
                self.writer == "auto" and robot_steps(episodes) < PROCESS_MIN_STEPS):
            return
        thread = self._writer_thread()
        if self._process is not None and not self._process.alive:
            # lost between jobs (those it took are on disk, or their failure was raised): another one
            log.warning("the writer process (pid %d) %s; starting another", self._process.pid, self._process.death())
            self._retire_process()
        if self._process is None:
            self._process = WriterProcess()
        self._pending.append(thread.submit(self._process.prepare, path, episodes, show))
        self._prepared = path

    def _queue_generation(self, path, generation: int, run_info: dict, episodes: list, checkpoint: dict,
                          show=()) -> None:
        """Hand a generation's episodes and the checkpoint that follows them to the writer
        thread (``evolution.writer.write_generation``), which writes them itself or has the
        writer process write the ones prepared there."""
        thread = self._writer_thread()
        prepared, self._prepared = self._prepared == path, None
        job = (self.run.root, self.exp.retain, self.exp.retain_generations, path, generation, run_info,
               None if prepared else episodes, checkpoint, show)
        self._pending.append(thread.submit(self._process.run if prepared else write_generation, *job))

    def _writer_thread(self) -> ThreadPoolExecutor:
        if self._thread is None:
            self._thread = ThreadPoolExecutor(1, thread_name_prefix="toytown-writer")
        return self._thread

    @property
    def writer_cpu(self) -> float:
        """CPU seconds the writer processes of this run have used so far (0 without one):
        with this process's own, what recording costs in work."""
        return self._process_cpu + (self._process.cpu_seconds if self._process is not None else 0.0)

    @property
    def writer_pid(self) -> int | None:
        """The writer process's id while it runs (None before the first large generation)."""
        return self._process.pid if self._process is not None else None

    def _retire_process(self) -> None:
        p, self._process = self._process, None
        if p is not None:
            try:
                p.close()
            finally:
                self._process_cpu += p.cpu_seconds

    def flush(self) -> None:
        """Wait until every queued episode file and checkpoint is on disk (re-raising a failed write)."""
        pending, self._pending = self._pending, []
        for f in pending:
            f.result()

    def close(self) -> None:
        """Wait for the queued writes, then stop the writer and let go of the run's lock."""
        try:
            self.flush()
        finally:
            try:
                if self._thread is not None:
                    self._thread.shutdown()
                    self._thread = None
            finally:
                try:
                    self._retire_process()
                finally:
                    self.run.unlock()

    def _evaluate_keeping_chunks(self, executor, job: Job, progress):
        """Evaluate on a rig that runs episode by episode (the gantry), writing each finished
        episode at once to ``episodes/gen-NNNN.partial-<time>.mcap``: a fault or Ctrl-C
        mid-generation keeps every episode finished before it (with its trial score; the
        individual's fitness is not known yet). The complete generation file replaces it."""
        stamp = time.strftime("%Y%m%d-%H%M%S")
        partial = self.run.episodes / f"gen-{self.generation:04d}.partial-{stamp}.mcap"
        writer = GenerationWriter(partial, self.generation, run_info={"seed": self.exp.seed, "partial": True})
        try:
            scores, episodes = executor.evaluate(job, progress, on_chunk=lambda eps: [writer.write(e) for e in eps])
        except BaseException:
            writer.close()
            log.warning("generation %d stopped: its finished episodes are kept in %s", self.generation, partial)
            raise
        writer.close()
        return scores, episodes, partial

    # ---------------------------------------------------------------- one generation

    @property
    def done(self) -> bool:
        return self.generation >= self.exp.generations

    def paired(self, specs) -> tuple:
        """``specs`` as the run's task pairs them (``Experiment.paired_swaps``, ``Task.pair_trials``)."""
        specs = tuple(specs)
        if not (self.exp.paired_swaps and self.exp.task):
            return specs
        from evolution.tasks import get_task
        return tuple(get_task(self.exp.task).pair_trials(specs))

    def make_job(self, seeds: np.ndarray) -> Job:
        specs = self.paired((i, t, int(seeds[i, t])) for i in range(self.exp.population)
                            for t in range(self.exp.trials_per_individual))
        return Job(
            genotypes=tuple(genotype_to_json(g) for g in self.population), specs=specs, scene=self.scene.to_dict(),
            steps=self.exp.steps, fitness=self.exp.fitness, generation=self.generation,
            record=self.exp.record != "none", link_cost=self.exp.link_cost,
            robot=dict(self.robot.__dict__), network=dict(self.network.__dict__),
            backend_options=self.backend_options, task=self.exp.task, robust=self.exp.robust,
            wall_response=self.exp.wall_response, distance_point=self.exp.distance_point,
            pose_grid=self.exp.pose_grid,
        )

    def step(self, executor, progress: Callable[[float], None] | None = None) -> GenerationReport:
        """Evaluate, record and breed one generation; returns its report."""
        t0 = time.perf_counter()
        g = self.generation
        n = self.exp.trials_per_individual
        if self.exp.common_trials:  # one draw of the generation's trials, for every individual
            seeds = np.repeat(self.rng.integers(0, 2**63 - 1, size=(1, n), dtype=np.int64), self.exp.population, axis=0)
        else:
            seeds = self.rng.integers(0, 2**63 - 1, size=(self.exp.population, n), dtype=np.int64)
        job = self.make_job(seeds)
        if job.record and getattr(executor, "name", "local") != "local":
            job = dataclasses.replace(job, pack=True)  # workers encode their episodes
        if job.record and getattr(executor, "streams_chunks", False):
            scores, episodes, partial = self._evaluate_keeping_chunks(executor, job, progress)
        else:
            scores, episodes = executor.evaluate(job, progress)
            partial = None
        self.flush()  # the last generation's episodes and checkpoint, written meanwhile
        trial_scores = scores.reshape(self.exp.population, self.exp.trials_per_individual)
        fitness = grouped_worst(trial_scores, self.exp.trials)
        best_i = int(np.argmax(fitness))
        best_episode = None
        path = None
        if episodes is not None:
            for e in episodes:
                e.meta.fitness = float(fitness[e.meta.individual])
            worst_trial = int(np.argmin(trial_scores[best_i]))
            best_episode = unpack(next(e for e in episodes if e.meta.individual == best_i and e.meta.trial == worst_trial))
            keep = episodes if self.exp.record == "all" else [e for e in episodes if e.meta.individual == best_i]
            path = self.run.episode_file(g)
            show = [best_episode.meta.episode_id]  # Foxglove's per-step messages: the generation's best only
            self._prepare_generation(path, keep, show, partial)
        summaries = [genotype_summary(x, self.network) for x in self.population]
        self.run.append_rows(self.run.population_csv, (
            [g, i, f"{fitness[i]:.6g}", f"{s['acceptance']:.6g}", f"{s['eccentricity']:.6g}", s["hidden"], s["links"],
             s["receptors"]]
            for i, s in enumerate(summaries)))
        finite = np.where(np.isfinite(fitness), fitness, np.nan)
        report = GenerationReport(
            generation=g, best=float(fitness[best_i]), median=float(np.nanmedian(finite)),
            worst=float(np.nanmin(finite)), mean=float(np.nanmean(finite)), best_individual=best_i,
            summary=summaries[best_i], wall_time=0.0, episodes_file=str(path) if path else None,
            best_episode=best_episode,
        )
        held = self.best
        champion = self._update_best(executor, fitness, best_i, g)
        if champion is not None:
            report.champion_mean, report.champion_fitness, trial = champion
            report.confirms_level = self.level is not None and bool(self.level_trials)
            if trial is not None:
                report.level_confirmed, report.level_judged = trial["fitness"], trial["judged"]
        improved = self.best is not held  # a new best was kept (rig.record.retention keeps its generation)
        self.population = next_generation(
            self.population, fitness, self.rng, crossover=self.exp.crossover, mutation=self.exp.mutation,
            pressure=self.exp.selection_pressure, elitism=self.exp.elitism, framing=self.exp.crossover_framing,
            hold_count=self.exp.hold_receptor_count, hold_optics=self.exp.hold_optics)
        self.generation = g + 1
        report.wall_time = time.perf_counter() - t0
        s = report.summary
        self.run.append_rows(self.run.fitness_csv, [[
            g, f"{report.best:.6g}", f"{report.median:.6g}", f"{report.worst:.6g}", f"{report.mean:.6g}", best_i,
            f"{s['acceptance']:.6g}", f"{s['eccentricity']:.6g}", s["hidden"], s["links"], f"{report.wall_time:.3f}",
            s["receptors"], "" if report.champion_mean is None else f"{report.champion_mean:.6g}"]])
        if path is not None:
            info = {"seed": self.exp.seed, "fitness": self.exp.fitness, "best_individual": best_i, "improved": improved}
            self._queue_generation(path, g, info, keep, self._checkpoint_state(), show)
        else:
            self._checkpoint()
        return report

    def _update_best(self, executor, fitness: np.ndarray, best_i: int, g: int) -> tuple | None:
        """Re-evaluate this generation's champions and keep the run's best (``best.json``);
        returns the champion's re-evaluated mean trial score, its fitness on the same
        fresh trials (``champions.fresh_fitness``) and, when that reaches ``self.level``,
        its fitness on the level's own trials (``champions.confirm_level``; else None), or
        None without re-evaluation. Under the ``"best"`` level rule the champion is the
        highest on that fitness, the challenge is decided on it, and the level is tried only
        when a new best's standing reaches it.

        A champion replaces the run's best only by beating it on common fresh trials
        (``champions`` module docstring). The seeds of the re-evaluation and of the
        challenge are drawn from the run's RNG every generation, in a fixed number, and
        those of a new best's statement and of a level's trials from streams of their own,
        so the run (and its resume) does not depend on whether the best improved. Without
        re-evaluation the best is the best noisy fitness, as before."""
        k = min(self.exp.reevaluate, self.exp.population)
        if self.exp.backend == "gantry" and not self.exp.reevaluate_on_gantry:
            k = 0
        if k == 0:
            if self.best is None or not self.best["fitness"] >= fitness[best_i]:  # a NaN best cannot freeze it
                self.best = {"fitness": float(fitness[best_i]), "generation": g, "individual": best_i,
                             "genotype": genotype_to_json(self.population[best_i])}
                self._write_best()
            return None
        n = self.exp.reevaluate_trials
        seeds = self.rng.integers(0, 2**63 - 1, size=(k, n), dtype=np.int64)
        confirm_seeds = self.rng.integers(0, 2**63 - 1, size=2 * n, dtype=np.int64)
        # under the "best" level rule the best is chosen, challenged and kept on the level's scale
        # (worst-of-trials), and only a new best is put to the level (champions.confirm_level)
        on_best = self.level is not None and bool(self.level_trials) and self.level_rule == "best"
        by = "fitness" if on_best else "mean"
        picked = reevaluate(self, executor, fitness, seeds, by=by)
        i = picked["individual"]
        score = picked["fitness"] if on_best else picked["selected_on"]

        def make_best(standing: float, beat: dict | None = None) -> None:
            # this generation's champion becomes the run's best, stated on trials of its own that no
            # choice uses (BEST_STREAM): its ``standing``, on which challenges are decided, comes from
            # other trials, so a lucky statement cannot keep it the best
            stated = confirm(self, executor, i, stream_seeds(self, g, BEST_STREAM, 2 * n))
            self.best = {"fitness": float(fitness[i]), "generation": g, "individual": i,
                         "genotype": genotype_to_json(self.population[i]), "selected_on": picked["selected_on"],
                         "selection_trials": n, "reevaluated": stated, "standing": standing,
                         **({"standing_on": "worst_of_trials"} if on_best else {}),
                         **({"beat": beat} if beat else {})}

        # a best from before 2026-12-24 has no standing: its stated mean is one
        standing = None if self.best is None else self.best.get(
            "standing", (self.best.get("reevaluated") or {}).get("mean"))
        held = self.best
        if standing is None or standing != standing:  # no best, or none with a score to defend (NaN: damaged)
            first = confirm(self, executor, i, confirm_seeds)
            make_best(first["worst_of_trials"] if on_best else first["mean"])
            self._write_best()
        elif not standing >= score:  # the champion challenges the best (champions.challenge)
            extra = max(0, self.exp.challenge_trials - 2 * n)   # a second round for a first-round winner
            more = stream_seeds(self, g, CHALLENGE_STREAM, extra) if extra else None
            mine, theirs, used = challenge(self, executor, i, self.best["genotype"], confirm_seeds, by=by, more=more)
            self.best["standing"] = theirs
            if mine > theirs:
                make_best(mine, {"mean": mine, "best_mean": theirs, "trials": used} if by == "mean" else
                          {"worst_of_trials": mine, "best_worst_of_trials": theirs, "trials": used})
            self._write_best()
        if on_best:  # only a new best, its standing at the level
            put = self.best is not held and self.best["standing"] >= self.level
        else:        # every champion whose re-evaluated fitness reaches the level
            put = self.level is not None and bool(self.level_trials) and picked["fitness"] >= self.level
        confirmed = None
        if put:
            confirmed = confirm_level(self, executor, i, g, self.level_trials, rule=self.level_rule,
                                      tries_before=self.level_tries)
            self.level_tries += 1
            if confirmed["judged"] >= self.level:
                # the champion a stage moves on with is the one its level's own trials confirmed:
                # it becomes the run's best even where the best it holds scored higher (under the
                # best rule it is the best already)
                if self.best.get("generation") != g or self.best.get("individual") != i:
                    make_best(picked["selected_on"])
                self.best["level_confirmed"] = {**confirmed, "level": self.level}
                self._write_best()
        return picked["selected_on"], picked["fitness"], confirmed

    def _write_best(self) -> None:
        g = genotype_from_json(self.best["genotype"], "<best>")
        info = best_file_info(self.best, self.exp, self.scene, self.robot, self.network)
        atomic_write(self.run.best, genotype_to_json(g, info))

    def run_all(self, executor, on_generation: Callable[[GenerationReport], None] | None = None) -> list[GenerationReport]:
        reports = []
        try:
            while not self.done:
                r = self.step(executor)
                reports.append(r)
                if on_generation:
                    on_generation(r)
        finally:
            self.close()
        return reports
