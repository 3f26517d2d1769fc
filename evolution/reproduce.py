"""`rig reproduce`: the paper's experiments (§5) over several seeds, and the evidence.

Conditions: E1 sighted and blind, E2 sighted, E3 sighted and blind. Each (condition,
seed) is an ordinary run directory under ``DIR/runs/``; runs go in parallel, one per
worker process. ``analyse`` reads them back and measures, for each run, the final
fitness and the behaviour (``evolution.behaviour``) of an early and the last winner;
``evolution.report`` turns that into the Markdown report.

An ablation (``rig reproduce --ablate CHOICE[,CHOICE]``) runs every condition again
under each other value of each named open choice (``evolution.config.OPEN_CHOICES``),
the others at their defaults: one ``Plan`` per setting, each in its own directory, all
runs in one pool. Only the episode files the analysis reads (the early and the last
generation) are kept once a run is done; the same command makes the others again.
"""

from __future__ import annotations

import csv
import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Callable

import numpy as np

from evolution import behaviour as bh
from evolution.config import Experiment
from evolution.stats import permutation_test  # noqa: F401  (the report's test, kept importable here)

CONDITIONS: dict[str, dict] = {
    "e1-sighted": {"fitness": "e1", "blind": False},
    "e1-blind": {"fitness": "e1", "blind": True},
    "e2-sighted": {"fitness": "e2", "blind": False},
    "e3-sighted": {"fitness": "e3", "blind": False},
    "e3-blind": {"fitness": "e3", "blind": True},
}


@dataclass(frozen=True)
class Plan:
    seeds: int = 8
    generations: int = 200
    population: int = 40
    trials: int = 4
    steps: int = 300
    workers: int = 0            # 0 = all cores
    settings: tuple = ()        # (name, value) of open choices set away from their defaults
    quick: bool = False         # a smoke test (``--quick``): the report says so
    pose_grid: bool = True      # the sim's pose lattice (Experiment.pose_grid); the committed reports predate it

    def experiment(self, condition: str, seed: int) -> Experiment:
        return Experiment(population=self.population, generations=self.generations, trials=self.trials,
                          steps=self.steps, seed=seed, record="best", pose_grid=self.pose_grid, **CONDITIONS[condition],
                          **dict(self.settings))

    @property
    def early_generation(self) -> int:
        """The generation whose winners stand for "early" (10 % into the run)."""
        return max(1, round(0.1 * self.generations)) - 1

    @property
    def label(self) -> str:
        return setting_label(self.settings)


QUICK = Plan(seeds=2, generations=3, population=8, trials=2, steps=60, quick=True)


def setting_label(settings) -> str:
    """A setting's name: "default", or e.g. "wall_response=mirror"."""
    return ",".join(f"{k}={v}" for k, v in settings) or "default"


def ablation_settings(choices: list[str]) -> list[tuple]:
    """The default setting, then each other value of each named choice (others at default)."""
    from evolution.config import OPEN_CHOICES

    bad = [c for c in choices if c not in OPEN_CHOICES]
    if bad:
        raise ValueError(f"unknown choice(s) {', '.join(bad)} (choose from {', '.join(OPEN_CHOICES)})")
    out = [()]
    for c in choices:
        default = getattr(Experiment(), c)
        out += [((c, v),) for v in OPEN_CHOICES[c] if v != default]
    return out


def run_one(root: str, condition: str, seed: int, plan: Plan) -> str:
    """One (condition, seed) run; resumes a run left unfinished by an earlier attempt."""
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import cylinder

    run = RunDir(Path(root) / "runs" / f"{condition}-seed{seed}")
    exp = plan.experiment(condition, seed)
    if run.checkpoint.exists():
        ev = Evolution.resume(run, cylinder(), exp)
    else:
        ev = Evolution(exp, run, cylinder())
        ev.start()
    ev.run_all(LocalExecutor())
    keep = {run.episode_file(plan.early_generation), run.episode_file(plan.generations - 1)}
    for f in run.episodes.glob("gen-*.mcap"):
        if f not in keep:
            f.unlink()
    return str(run.root)


def add_run_time(root: Path, plan: Plan, seconds: float) -> float:
    """Add ``seconds`` to the wall time the runs in ``root`` took (kept in ``timing.json``,
    so a report re-made from finished runs still states what running them cost)."""
    import dataclasses
    import json

    path = Path(root) / "timing.json"
    try:
        d = json.loads(path.read_text())
    except (FileNotFoundError, ValueError):
        d = {}
    want = json.loads(json.dumps(dataclasses.asdict(plan)))  # as stored: tuples become lists
    if d.get("plan") != want:
        d = {"plan": want, "seconds": 0.0}
    d["seconds"] = float(d["seconds"]) + seconds
    from evolution.rundir import atomic_write
    atomic_write(path, json.dumps(d, indent=1))
    return d["seconds"]


def _ignore_sigint() -> None:
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's (see evolution.executors)


def run_all(root: Path, plan: Plan, progress: Callable[[str], None] | None = None) -> list[Path]:
    """Every condition × seed, in parallel worker processes."""
    return run_settings([(root, plan)], progress)


def run_settings(pairs: list[tuple[Path, Plan]], progress: Callable[[str], None] | None = None) -> list[Path]:
    """Every condition × seed of every (directory, plan), in one pool of worker processes."""
    # seed by seed across every setting and condition: a stop part-way leaves whole seeds of every setting
    jobs = [(str(root), c, s, plan) for s in range(1, max(p.seeds for _, p in pairs) + 1)
            for root, plan in pairs for c in CONDITIONS if s <= plan.seeds]
    workers = pairs[0][1].workers or os.cpu_count() or 1
    out = []
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_ignore_sigint) as pool:
        futures = {pool.submit(run_one, *job): job for job in jobs}
        for f in as_completed(futures):
            out.append(Path(f.result()))
            if progress:
                _, c, s, plan = futures[f]
                progress(f"{plan.label}: {c} seed {s} done ({len(out)}/{len(jobs)})")
    return sorted(out)


@dataclass
class Winner:
    """The behaviour of one generation's best individual, over its recorded trials."""

    generation: int
    fitness: float
    acceptance: float
    eccentricity: float
    backward: float          # share of its trials spent mostly travelling backwards
    circling: float          # share of its trials in tight circles
    looping: float           # share of its trials looping wider
    on_off: float            # mean share of steps with one motor full on, one off
    reversing: float         # share of its trials with at least one reversal
    correlation: float       # mean |r| of vision and motors over its trials
    null95: float = 0.0      # 95th percentile of that mean under the circular-shift null
    steps: int = 0           # steps per trial

    @property
    def uses_vision(self) -> bool:
        """Its vision–motor |r| beats the 95th percentile of its own circular-shift null."""
        return self.correlation > self.null95 and self.null95 > 0

    @property
    def eccentricity_travel(self) -> float:
        """β measured from the direction of travel: π − β for a robot that mostly moves
        backwards (the paper's footnote 3: forwards and backwards are dual)."""
        return math.pi - self.eccentricity if self.backward > 0.5 else self.eccentricity


@dataclass
class RunResult:
    condition: str
    seed: int
    path: Path
    best: list[float] = field(default_factory=list)     # per generation
    median: list[float] = field(default_factory=list)
    early: Winner | None = None
    final: Winner | None = None
    champion: float = float("nan")   # best.json's stated re-evaluated mean (the last noisy best without one)


def winner(path: Path) -> Winner:
    """Measure the best individual recorded in one generation's MCAP."""
    from rig.record import read_episodes

    eps = list(read_episodes(path))
    best = max(e.meta.fitness for e in eps)
    mine = [e for e in eps if e.meta.fitness == best]
    ind = mine[0].meta.individual
    mine = [e for e in mine if e.meta.individual == ind]
    m = mine[0].meta
    return Winner(
        generation=m.generation, fitness=float(best), acceptance=float(m.acceptance),
        eccentricity=max((abs(d) for d in m.directions), default=0.0),
        backward=float(np.mean([bh.axial_velocity(e.poses).sum() < 0 for e in mine])),
        circling=float(np.mean([bh.circling(e.poses)[1] for e in mine])),
        looping=float(np.mean([bh.looping(e.poses)[1] for e in mine])),
        on_off=float(np.mean([bh.one_motor_on_one_off(e.motors) for e in mine])),
        reversing=float(np.mean([bh.reversals(e.poses) > 0 for e in mine])),
        correlation=float(np.mean([bh.vision_motor_correlation(e.eyes, e.motors) for e in mine])),
        null95=float(np.percentile(null, 95)) if len(null := bh.vision_motor_null(
            [e.eyes for e in mine], [e.motors for e in mine], seed=m.generation)) else 0.0,
        steps=int(len(mine[0].motors)),
    )


def analyse(root: Path, plan: Plan) -> list[RunResult]:
    results = []
    for c in CONDITIONS:
        for s in range(1, plan.seeds + 1):
            p = Path(root) / "runs" / f"{c}-seed{s}"
            r = RunResult(c, s, p)
            with open(p / "fitness.csv") as f:
                rows = list(csv.DictReader(f))
            r.best = [float(x["best"]) for x in rows]
            r.median = [float(x["median"]) for x in rows]
            last = len(rows) - 1
            r.early = winner(p / "episodes" / f"gen-{plan.early_generation:04d}.mcap")
            r.final = winner(p / "episodes" / f"gen-{last:04d}.mcap")
            r.champion = champion_score(p, r.best[-1])
            results.append(r)
    return results


def champion_score(run: Path, fallback: float) -> float:
    """The stated re-evaluated mean of a run's ``best.json`` (``fallback`` without one)."""
    import json

    try:
        score = json.loads((Path(run) / "best.json").read_text()).get("info", {}).get("score")
        return float(score["mean"]) if isinstance(score, dict) else fallback
    except (OSError, ValueError, KeyError, TypeError):
        return fallback
