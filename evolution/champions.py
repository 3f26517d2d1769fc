"""Champions re-evaluated: the run's best is the best robot on fresh trials, not the luckiest noisy score.

Each generation the ``reevaluate`` best individuals by noisy fitness (worst of the
generation's trials) are run again on ``reevaluate_trials`` fresh trials each; the one
with the highest mean trial score is the generation's champion, and it replaces the
run's best when its mean beats the mean the best was selected on. A new best is then
scored once more on ``2 × reevaluate_trials`` further fresh trials, and that score —
independent of both selections, so free of their winner's curse — is what
``best.json`` states. Every seed comes from the run's RNG (``evolution.loop``).

``best.json`` is a genotype file whose ``info`` object says what it is::

    info.what          "best re-evaluated individual" (or "best noisy fitness" without re-evaluation)
    info.score         {"measure": "mean trial score", "mean", "ci95": [lo, hi] (Student t), "sd",
                        "worst", "trials", "fitness"}: the stated score, on trials not used to pick it
    info.selection     {"noisy_fitness": worst of the generation's trials it was bred on,
                        "reevaluated_mean": the mean it was picked on, "reevaluated_trials",
                        and, for the champion a curriculum stage moved on with, "level_confirmed":
                        {"fitness" on the level's own trials, "trials", "level"}}
                       A stage whose level is confirmed (``evolution.curriculum``) saves the
                       confirmed champion as its best, even where an earlier champion that
                       its level's trials refused was picked on a higher mean.
    info.generation, info.individual, info.run_seed, info.fitness, info.task, info.scene (name)
    info.config        {"experiment": …, "robot": …, "network": …, "scene": the scene table}:
                       everything ``rig run`` needs to score it again in the setting that made it
"""

from __future__ import annotations

import dataclasses

import numpy as np

from evolution.stats import mean_interval


def _job(ev, specs):
    base = ev.make_job(np.zeros((ev.exp.population, ev.exp.trials_per_individual), dtype=np.int64))
    return dataclasses.replace(base, specs=ev.paired(specs), record=False)


def reevaluate(ev, executor, fitness: np.ndarray, seeds: np.ndarray) -> dict:
    """Score the ``len(seeds)`` best by ``fitness`` on ``seeds`` (k, n); the champion:
    {"individual", "selected_on" (its mean), "means" (all k), "candidates", "fitness" (its
    ``fresh_fitness``: worst-of-trials on the fresh trials, the noisy fitness's scale)}."""
    f = np.nan_to_num(np.asarray(fitness, dtype=float), nan=-np.inf)
    k, n = seeds.shape
    cand = [int(i) for i in np.argsort(-f, kind="stable")[:k]]
    specs = [(i, t, int(seeds[c, t])) for c, i in enumerate(cand) for t in range(n)]
    scores, _ = executor.evaluate(_job(ev, specs))
    per = np.asarray(scores, float).reshape(k, n)
    means = per.mean(axis=1)
    means = np.where(np.isfinite(means), means, -np.inf)
    c = int(np.argmax(means))
    return {"individual": cand[c], "selected_on": float(means[c]), "means": means.tolist(), "candidates": cand,
            "fitness": fresh_fitness(per[c], ev.exp.trials)}


def fresh_fitness(scores, trials: int) -> float:
    """A fitness on the noisy fitness's own scale from fresh trial scores: the mean, over
    consecutive groups of ``trials``, of each group's worst (as a generation scores an
    individual); with fewer scores than ``trials``, their worst. A level set on the fitness
    (``Task.level``) is judged against this, not against the mean trial score, which a
    worst-of-trials level would flatter."""
    s = np.asarray(scores, float)
    g = len(s) // trials
    if g == 0:
        return float(np.min(s))
    return float(np.mean(s[:g * trials].reshape(g, trials).min(axis=1)))


def confirm(ev, executor, individual: int, seeds: np.ndarray) -> dict:
    """The stated score of a new best: its mean, 95 % interval, sd and worst over ``seeds``."""
    specs = [(individual, t, int(s)) for t, s in enumerate(seeds)]
    scores, _ = executor.evaluate(_job(ev, specs))
    iv = mean_interval(scores)
    return {"measure": "mean trial score", "mean": iv.mean, "ci95": [iv.lo, iv.hi], "sd": iv.sd,
            "worst": float(np.min(scores)), "trials": iv.n}


LEVEL_STREAM = 0x6C6576656C
"""Mixed with the run's seed and the generation into the seeds of a level's own trials
(``confirm_level``): drawn from their own stream, so a run that confirms a level draws
the same episodes, and breeds the same populations, as one that does not."""


def confirm_level(ev, executor, individual: int, generation: int, trials: int) -> float:
    """A champion put to its level's own trials: its ``fresh_fitness`` on ``trials`` fresh
    trials whose seeds come from (run seed, generation, ``LEVEL_STREAM``), used by nothing
    else. The champion was picked as the best of the re-evaluated on the re-evaluation's
    trials, and a level is tried every generation, so the first re-evaluated fitness at or
    above a level is the luckiest of many; this score is free of both choices. It is not free
    of the tries: a level is tried again each generation a champion is refused, so a champion
    whose fitness lies a little below the level passes one try in several, by luck
    (``Stage.unconfirmed`` counts the refusals before the try that passed). Re-measure a
    champion that reached a level on new trials (``reports/scripts/fresh_level.py``) before
    taking the level as held."""
    seeds = np.random.default_rng([int(ev.exp.seed), int(generation), LEVEL_STREAM]).integers(
        0, 2**63 - 1, size=trials, dtype=np.int64)
    specs = [(individual, t, int(s)) for t, s in enumerate(seeds)]
    scores, _ = executor.evaluate(_job(ev, specs))
    return fresh_fitness(scores, ev.exp.trials)


def best_file_info(best: dict, exp, scene, robot, network) -> dict:
    """The ``info`` object of ``best.json`` (module docstring)."""
    stated = best.get("reevaluated")
    info = {
        "what": "best re-evaluated individual" if stated else "best noisy fitness (not re-evaluated)",
        "score": ({**stated, "fitness": exp.task or exp.fitness} if stated else None),
        "selection": {"noisy_fitness": best["fitness"], "reevaluated_mean": best.get("selected_on"),
                      "reevaluated_trials": best.get("selection_trials"),
                      **({"level_confirmed": best["level_confirmed"]} if "level_confirmed" in best else {})},
        "generation": best["generation"], "individual": best["individual"], "run_seed": exp.seed,
        "fitness": exp.fitness, "task": exp.task, "scene": scene.name,
        "config": {"experiment": exp.to_dict(), "robot": dict(robot.__dict__), "network": dict(network.__dict__),
                   "scene": scene.to_dict()},
    }
    return info
