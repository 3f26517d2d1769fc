"""Incremental evolution over a succession of tasks (paper §6.1, SAGA's principle).

``rig curriculum --tasks a,b,c`` evolves task after task in one directory::

    CUR/curriculum.json        the plan and, per task, where it stopped and why
    CUR/01-a/ CUR/02-b/ ...    an ordinary run directory per task

Each task's generation 0 is the previous task's last population, unchanged; a task
moves on when it reaches the task's level (``Task.level`` or one given) or its
generation budget is spent, whichever comes first; the record says which generation
moved on and why. A stopped curriculum resumes at the task under way.

*Reaching* the level is judged on fresh trials, not on the generation's best noisy
fitness (which is the luckiest of the population's draws: a worst-of-4 that happened to
miss every bad start). With champion re-evaluation on (the default, ``reevaluate`` ≥ 1)
a generation reaches the level when its re-evaluated champion's fitness on its fresh
trials (``evolution.champions.fresh_fitness``: the mean of the worst of each group of
``trials`` fresh trials, so on the same scale as the level) is at or above it; without
re-evaluation, when the best noisy fitness is. ``Stage.best`` keeps the best noisy
fitness, ``Stage.best_fresh`` the best fitness on fresh trials, side by side.

*Confirmed* on trials of its own: the re-evaluated champion is the best of several on
the re-evaluation's trials, and a level is tried every generation, so over hundreds of
generations the first re-evaluated fitness at or above the level is the luckiest of many
(on 64 new trials, none of the 2026-12 report's shape champions judged to have reached
175 scored it: ``reports/curriculum/``). So in a plan made now each stage has
``level_trials`` (``LEVEL_TRIALS``; ``rig curriculum --level-trials``): a champion whose
re-evaluated fitness reaches the level is scored on that many more fresh trials, drawn
for that alone (``evolution.champions.confirm_level``), and the stage reaches its level
only if that score does too; ``Stage.confirmed`` keeps the score that did,
``Stage.unconfirmed`` how many generations reached the level on the re-evaluation but
not on their own trials. ``level_trials = 0`` (every plan written before this, whose
record has no such field) judges on the re-evaluation alone, as before.

The confirmation is tried again in every generation whose champion reaches the level on its
re-evaluation, so judged on its fitness alone it too is passed by luck when it is tried
often: in the 2026-12-23 runs the three shape stages that passed it after 20, 33 and 79
refusals scored below 175 on 256 new trials (158.9 [150.6, 167.2], 172.5 [167.8, 177.1],
158.1 [147.8, 168.4]; ``reports/curriculum/``). So a plan made from 2026-12-24 on judges it
by ``Stage.level_rule = "bound"`` (``LEVEL_RULE``; ``rig curriculum --level-rule``) on
``LEVEL_TRIALS`` = 128 trials: the stage's k-th try passes only when the one-sided lower
confidence bound of the champion's fitness there, at an error α·6/(π²k²), is at or above the
level, so a stage moves on with a champion below its level with probability at most
α = 5 % however many tries it takes (``evolution.champions.confirm_level``).
``Stage.judged`` keeps the bound that passed, beside ``Stage.confirmed``, the fitness. A
record without ``level_rule`` (every plan before) is judged on the fitness (``"point"``),
as it was made, so it resumes as it would have run.

Under ``"bound"`` a champion is tried whenever its 8-trial re-evaluated fitness reaches the
level, which a champion near the level does often (278 tries in one seed of the
2026-12-24 shape arm, by when the bar stood six standard errors below the mean).
``Stage.level_rule = "best"`` (``LEVEL_RULE`` since the second session of 2026-12-24) judges
by the same bound but tries only a new best: the stage's
run chooses, challenges and keeps its best on the level's scale (the worst of each
``trials``, not the mean trial score), and a champion that has just beaten the best on the
challenge's trials, its fitness there at the level, is put to the level's own trials once.
The guarantee is the same; a stage spends its error over its new bests, not its champions.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from evolution.config import Experiment
from evolution.loop import Evolution, GenerationReport
from evolution.rundir import RunDir, RunError, atomic_write
from evolution.tasks import get_task

PLAN_FORMAT = "toytown-curriculum/1"
LEVEL_TRIALS = 128
"""A new plan's trials to confirm a level on: 32 groups of the default 4, enough groups for
the ``bound`` rule's t to stay near the normal's (module docstring; 32 before 2026-12-24)."""
LEVEL_RULE = "best"
"""A new plan's rule for judging a confirmation (``evolution.champions.confirm_level``):
``"best"`` from the second session of 2026-12-24 (``"bound"`` from its first). On the held
travel-facing shape arm's populations, the same in both, it tried 36 times where ``"bound"``
tried 534, and neither passed (module docstring)."""


@dataclass
class Stage:
    task: str
    level: float
    budget: int
    generations: int = 0          # run so far
    reached_at: int | None = None  # generation that reached the level (judged on fresh trials; module docstring)
    best: float = float("-inf")   # best noisy fitness
    done: bool = False
    best_fresh: float | None = None  # best champion fitness on fresh trials (None: no re-evaluation)
    level_trials: int = 0            # fresh trials a level is confirmed on (0: not confirmed; module docstring)
    confirmed: float | None = None   # the confirming score of the generation that reached the level
    unconfirmed: int = 0             # generations that reached the level on re-evaluation but not on their own trials
    level_rule: str = "point"        # how a confirmation is judged (champions.confirm_level; a record without: point)
    judged: float | None = None      # the value the rule compared with the level, for the try that passed

    def stop_reasons(self) -> list[str]:
        """Why this stage stops (empty while it goes on)."""
        r = []
        if self.reached_at is not None:
            r.append(f"reached level {self.level:g} at generation {self.reached_at}")
        if self.generations >= self.budget:
            r.append(f"generation budget {self.budget} spent")
        return r


def check_level_rule(rule, trials: int, group: int, error, where: str = "") -> None:
    """Raises ``error`` unless ``rule`` is one the loop knows, with the groups of ``group``
    trials the ``bound`` and ``best`` rules need among ``trials``."""
    from evolution.champions import BOUND_RULES, LEVEL_RULES
    if rule not in LEVEL_RULES:
        raise error(f"{where}level_rule must be one of {', '.join(LEVEL_RULES)}, got {rule!r}")
    if rule in BOUND_RULES and trials and trials < 2 * group:
        raise error(f"{where}the {rule} rule needs level_trials >= {2 * group} (two groups of {group}), got {trials}")


class Curriculum:
    def __init__(self, root: Path, stages: list[Stage], base: Experiment):
        self.root = Path(root)
        self.stages = stages
        self.base = base

    @classmethod
    def plan(cls, root: Path, tasks: list[str], base: Experiment, *, budget: int | list[int],
             levels: list[float] | None = None, level_trials: int = LEVEL_TRIALS, level_rule: str = LEVEL_RULE):
        """A new curriculum in ``root``: ``budget`` is one generation budget for every
        task, or a list of one per task (a first stage that must teach a lineage to see
        can be given longer than the later ones); each stage's level is confirmed on
        ``level_trials`` fresh trials of its own (0: judged on the re-evaluation alone), judged
        by ``level_rule`` (``evolution.champions.confirm_level``)."""
        for t in tasks:
            get_task(t)  # an unknown name fails before anything is written
        if levels is not None and len(levels) != len(tasks):
            raise RunError(f"{len(levels)} levels for {len(tasks)} tasks")
        budgets = list(budget) if isinstance(budget, (list, tuple)) else [budget] * len(tasks)
        if len(budgets) != len(tasks):
            raise RunError(f"{len(budgets)} budgets for {len(tasks)} tasks")
        if not all(isinstance(b, int) and not isinstance(b, bool) and b >= 1 for b in budgets):
            raise RunError(f"budgets must be whole numbers of generations >= 1, got {budgets}")
        if isinstance(level_trials, bool) or not isinstance(level_trials, int) or level_trials < 0:
            raise RunError(f"level_trials must be a whole number >= 0, got {level_trials!r}")
        check_level_rule(level_rule, level_trials, base.trials, RunError)
        stages = [Stage(t, levels[i] if levels else get_task(t).level, budgets[i], level_trials=level_trials,
                        level_rule=level_rule) for i, t in enumerate(tasks)]
        root = Path(root)
        if root.exists() and any(p.name not in ("rig.lock", "rig.log") for p in root.iterdir()):
            raise RunError(f"{root}: curriculum directory exists and is not empty (use --resume {root})")
        root.mkdir(parents=True, exist_ok=True)
        c = cls(root, stages, base)
        c.save()
        return c

    @classmethod
    def load(cls, root: Path) -> "Curriculum":
        path = Path(root) / "curriculum.json"
        if not path.exists():
            raise RunError(f"{root}: no curriculum.json (not a curriculum directory)")
        from rig import safeio
        d = safeio.load_json(path, limit=16 << 20, error=RunError, what="curriculum file")
        if not isinstance(d, dict) or d.get("format") != PLAN_FORMAT:
            raise RunError(f"{path}: not a toytown curriculum ({PLAN_FORMAT!r} expected)")
        from evolution.config import experiment_from_dict
        stages = d.get("stages")
        if not isinstance(stages, list) or not stages:
            raise RunError(f"{path}: 'stages' must be a non-empty list")
        try:
            plan = [Stage(**s) for s in stages]
        except TypeError as e:
            raise RunError(f"{path}: damaged stage in 'stages': {e}") from None
        for i, st in enumerate(plan):
            w = f"{path}: stages[{i}]"
            safeio.text(st.task, f"{w}.task", error=RunError)
            safeio.number(st.level, f"{w}.level", error=RunError)
            safeio.integer(st.budget, f"{w}.budget", lo=1, error=RunError)
            safeio.integer(st.generations, f"{w}.generations", lo=0, error=RunError)
            if st.reached_at is not None:
                safeio.integer(st.reached_at, f"{w}.reached_at", lo=0, error=RunError)
            if isinstance(st.best, bool) or not isinstance(st.best, (int, float)) or st.best != st.best:
                raise RunError(f"{w}.best must be a number, got {safeio._short(st.best)}")
            if not isinstance(st.done, bool):
                raise RunError(f"{w}.done must be true or false")
            if st.best_fresh is not None:
                safeio.number(st.best_fresh, f"{w}.best_fresh", error=RunError)
            safeio.integer(st.level_trials, f"{w}.level_trials", lo=0, error=RunError)
            if st.confirmed is not None:
                safeio.number(st.confirmed, f"{w}.confirmed", error=RunError)
            safeio.integer(st.unconfirmed, f"{w}.unconfirmed", lo=0, error=RunError)
            if st.judged is not None:
                safeio.number(st.judged, f"{w}.judged", error=RunError)
        made = d.get("experiment")
        if isinstance(made, dict) and "challenge_trials" not in made:   # a plan from before: its challenges had one round
            made = {**made, "challenge_trials": 0}
        base = experiment_from_dict(made, f"{path} experiment")
        for i, st in enumerate(plan):
            check_level_rule(st.level_rule, st.level_trials, base.trials, RunError, f"{path}: stages[{i}]: ")
        return cls(root, plan, base)

    def save(self) -> None:
        atomic_write(self.root / "curriculum.json", json.dumps(
            {"format": PLAN_FORMAT, "experiment": self.base.to_dict(), "stages": [s.__dict__ for s in self.stages]},
            indent=1))

    def run_dir(self, i: int) -> RunDir:
        return RunDir(self.root / f"{i + 1:02d}-{self.stages[i].task}")

    def run(self, executor, on_generation: Callable[[int, GenerationReport], None] | None = None,
            on_stage: Callable[[int, Stage], None] | None = None) -> list[Stage]:
        previous = None
        for i, st in enumerate(self.stages):
            run = self.run_dir(i)
            task = get_task(st.task)
            exp = self.base.replace(task=st.task, scene=task.scene_name, generations=st.budget)
            if st.done:
                done = Evolution.resume(run, task.scene, exp)
                done.close()  # read only for its population; lets go of its lock
                previous = done.population
                continue
            if run.checkpoint.exists():
                ev = Evolution.resume(run, task.scene, exp)
            else:
                ev = Evolution(exp, run, task.scene, backend_options=task.backend_options)
                ev.start(population=previous)
            ev.level, ev.level_trials, ev.level_rule, ev.level_tries = (st.level, st.level_trials, st.level_rule,
                                                                        st.unconfirmed)
            try:
                while not st.stop_reasons():
                    rep = ev.step(executor)
                    ev.flush()  # the record never runs ahead of the checkpoint it describes
                    st.generations = ev.generation
                    st.best = max(st.best, rep.best)
                    if rep.champion_fitness is not None and math.isfinite(rep.champion_fitness):
                        st.best_fresh = max(st.best_fresh if st.best_fresh is not None else -math.inf,
                                            rep.champion_fitness)
                    if st.reached_at is None and rep.level_fitness >= st.level:
                        st.reached_at = rep.generation
                        st.confirmed, st.judged = rep.level_confirmed, rep.level_judged
                    elif rep.level_confirmed is not None:
                        st.unconfirmed += 1
                    self.save()
                    if on_generation:
                        on_generation(i, rep)
            finally:
                ev.close()
            st.done = True
            self.save()
            if on_stage:
                on_stage(i, st)
            previous = ev.population
        return self.stages
