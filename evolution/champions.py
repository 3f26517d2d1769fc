"""Champions re-evaluated: the run's best is the best robot on fresh trials, not the luckiest noisy score.

Each generation the ``reevaluate`` best individuals by noisy fitness (worst of the
generation's trials) are run again on ``reevaluate_trials`` fresh trials each; the one
with the highest mean trial score is the generation's champion.

The champion's mean is the best of several on few trials, so it is lucky, and a run's best
must not be the luckiest champion of a thousand generations. So the run's best holds a
*standing*: its mean trial score on the latest fresh trials it was scored on for a decision.
A champion whose picked mean beats the best's standing challenges it (``challenge``): both
are scored on the same ``2 × reevaluate_trials`` fresh trials (paired: one start and one
noise for both), the best's standing becomes its mean there, and the champion replaces it
only if it scored higher on them, taking its mean there as its standing. From 2026-12-24
(``Experiment.challenge_trials``, 64 by default) a champion that wins that first round is
scored with the best on more common trials (``CHALLENGE_STREAM``), up to ``challenge_trials``
in all, and the challenge is decided, and both standings taken, on all of them. (The run's first
best takes as its standing its mean on those trials, scored alone.) A new best is then
scored once more on ``2 × reevaluate_trials`` trials of its own (``BEST_STREAM``), and that
score is what ``best.json`` states. No decision uses it — not the challenges, which are
decided on the standing — so it is free of every selection's winner's curse, the survival
of a best included: a best whose statement were its standing would stay the best longer
the luckier its statement, and the surviving best's statement would be high (measured so on
the default run, seed 1: stated 428.6 [373.8, 483.3], 335.5 [320.7, 350.4] on 400 new
trials). (Before 2026-12-24 a champion replaced the best when its picked mean beat the mean
the best had been picked on; a best picked early on a lucky 8 trials then stood for the
whole run: in the 2026-12-23 shape runs, best means picked on 188–216 were stated at
122–202.) Every seed comes from the run's RNG (``evolution.loop``) but the statement's and
the level's, which have streams of their own.

``best.json`` is a genotype file whose ``info`` object says what it is::

    info.what          "best re-evaluated individual" (or "best noisy fitness" without re-evaluation)
    info.score         {"measure": "mean trial score", "mean", "ci95": [lo, hi] (Student t), "sd",
                        "worst", "trials", "fitness", and from 2026-12-24 "worst_of_trials" (the
                        noisy fitness's scale, ``fresh_fitness``)}: the stated score, on trials
                        not used to pick it
    info.selection     {"noisy_fitness": worst of the generation's trials it was bred on,
                        "reevaluated_mean": the mean it was picked on, "reevaluated_trials",
                        "beat": {"mean", "best_mean", "trials"} — its mean and the best it
                        replaced on the challenge's common trials (absent for a run's first best),
                        "standing": its mean on the latest trials it was scored on (or, with
                        "standing_on": "worst_of_trials", under the ``best`` level rule, its
                        ``fresh_fitness`` there, the scale it was chosen and challenged on),
                        and, for the champion a curriculum stage moved on with, "level_confirmed":
                        {"fitness" on the level's own trials, "trials", "level", and from
                        2026-12-24 "rule", "judged", "try", "alpha" (``confirm_level``)}}
                       A stage whose level is confirmed (``evolution.curriculum``) saves the
                       confirmed champion as its best, even where an earlier champion that
                       its level's trials refused was picked on a higher mean.
    info.generation, info.individual, info.run_seed, info.fitness, info.task, info.scene (name)
    info.config        {"experiment": …, "robot": …, "network": …, "scene": the scene table}:
                       everything ``rig run`` needs to score it again in the setting that made it
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from evolution.stats import mean_interval, t_upper


def _job(ev, specs):
    base = ev.make_job(np.zeros((ev.exp.population, ev.exp.trials_per_individual), dtype=np.int64))
    return dataclasses.replace(base, specs=ev.paired(specs), record=False)


def reevaluate(ev, executor, fitness: np.ndarray, seeds: np.ndarray, by: str = "mean") -> dict:
    """Score the ``len(seeds)`` best by ``fitness`` on ``seeds`` (k, n); the champion, the
    highest by ``by`` ("mean": mean trial score; "fitness": ``fresh_fitness``):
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
    if by == "fitness":
        fits = np.array([fresh_fitness(row, ev.exp.trials) for row in per])
        c = int(np.argmax(np.where(np.isfinite(fits), fits, -np.inf)))
    else:
        c = int(np.argmax(means))
    return {"individual": cand[c], "selected_on": float(means[c]), "means": means.tolist(), "candidates": cand,
            "fitness": fresh_fitness(per[c], ev.exp.trials)}


def group_worsts(scores, trials: int) -> np.ndarray:
    """The worst of each consecutive group of ``trials`` scores (a trailing part group dropped)."""
    s = np.asarray(scores, float)
    g = len(s) // trials
    return s[:g * trials].reshape(g, trials).min(axis=1)


def fresh_fitness(scores, trials: int) -> float:
    """A fitness on the noisy fitness's own scale from fresh trial scores: the mean, over
    consecutive groups of ``trials``, of each group's worst (as a generation scores an
    individual); with fewer scores than ``trials``, their worst. A level set on the fitness
    (``Task.level``) is judged against this, not against the mean trial score, which a
    worst-of-trials level would flatter."""
    s = np.asarray(scores, float)
    if len(s) < trials:
        return float(np.min(s))
    return float(np.mean(group_worsts(s, trials)))


def confirm(ev, executor, individual: int, seeds: np.ndarray) -> dict:
    """The stated score of a new best: its mean, 95 % interval, sd and worst over ``seeds``,
    and its ``worst_of_trials`` (``fresh_fitness``: the noisy fitness's and a level's scale)."""
    specs = [(individual, t, int(s)) for t, s in enumerate(seeds)]
    scores, _ = executor.evaluate(_job(ev, specs))
    iv = mean_interval(scores)
    return {"measure": "mean trial score", "mean": iv.mean, "ci95": [iv.lo, iv.hi], "sd": iv.sd,
            "worst": float(np.min(scores)), "trials": iv.n, "worst_of_trials": fresh_fitness(scores, ev.exp.trials)}


LEVEL_STREAM = 0x6C6576656C
"""Mixed with the run's seed and the generation into the seeds of a level's own trials
(``confirm_level``): drawn from their own stream, so a run that confirms a level draws
the same episodes, and breeds the same populations, as one that does not."""


LEVEL_RULES = ("point", "bound", "best")
"""How a champion put to its level's own trials is judged (``confirm_level``), and which
champions are put to them (``evolution.loop.Evolution._update_best``)."""
BOUND_RULES = ("bound", "best")
"""The rules that judge by the lower bound (``level_bound``), needing two groups of trials."""
LEVEL_ALPHA = 0.05
"""The ``bound`` rule's error, over all the tries of a stage together."""


def level_alpha(k: int, alpha: float = LEVEL_ALPHA) -> float:
    """The one-sided error spent on a stage's ``k``-th try at its level (k ≥ 1):
    alpha · 6 / (π² k²), so the tries' errors sum to at most ``alpha`` however many there are."""
    return alpha * 6 / (math.pi ** 2 * k * k)


def confirm_level(ev, executor, individual: int, generation: int, trials: int, *, rule: str = "point",
                  tries_before: int = 0) -> dict:
    """A champion put to its level's own trials, ``trials`` fresh ones whose seeds come from
    (run seed, generation, ``LEVEL_STREAM``), used by nothing else. Returns {"fitness": its
    ``fresh_fitness`` on them, "judged": what the level is compared with, "rule", "try": k,
    "alpha", "trials"}.

    The champion was picked as the best of the re-evaluated on the re-evaluation's trials,
    and a level is tried every generation, so the first re-evaluated fitness at or above a
    level is the luckiest of many; the level's own trials are free of both choices. They are
    not free of the tries: a level is tried again each generation a champion is refused.

    - ``rule="point"`` (every plan and record written before 2026-12-24): judged on the
      fitness itself. A champion whose fitness lies a little below the level passes one try
      in several, by luck: the three shape stages of the 2026-12-23 report that passed after
      20, 33 and 79 refusals scored 158.9, 172.5 and 158.1 on 256 new trials, against 175.
    - ``rule="bound"`` (new plans in the first session of 2026-12-24): judged on the one-sided lower confidence bound of that
      fitness, mean − t(1 − α_k; g − 1) · sd / √g over the g groups' worsts, with
      α_k = ``level_alpha(k)`` for the stage's k-th try (``tries_before`` + 1). A stage then
      moves on with a champion whose fitness lies below its level with probability at most
      ``LEVEL_ALPHA`` over all its tries (the union bound; t treats the groups' worsts as
      normal), at the price that a champion must clear the level by more the more often
      the stage has been refused. It needs at least two groups of ``ev.exp.trials``.
    - ``rule="best"`` (new plans from 2026-12-24, second session): judged as ``bound``, but
      the run chooses, challenges and keeps its best on the level's scale (``fresh_fitness``,
      not the mean trial score), and only a new best whose standing (its fitness on the
      challenge's trials) reaches the level is put to it — once, when it becomes the best.
      Under ``bound`` every champion whose 8-trial fitness reached the level was tried
      (278 tries in one seed of the 2026-12-24 arm), and by then the bar stood six standard
      errors below the mean; a stage now spends its error on as many tries as it has new
      bests at the level. The guarantee is the same (each try's trials are its own; the
      union bound does not care which champions were tried). The price: a best that is
      above its level but refused holds the stage until a champion beats it."""
    if rule not in LEVEL_RULES:
        raise ValueError(f"level rule must be one of {', '.join(LEVEL_RULES)}, got {rule!r}")
    seeds = stream_seeds(ev, generation, LEVEL_STREAM, trials)
    specs = [(individual, t, int(s)) for t, s in enumerate(seeds)]
    scores, _ = executor.evaluate(_job(ev, specs))
    fitness = fresh_fitness(scores, ev.exp.trials)
    k = int(tries_before) + 1
    out = {"fitness": fitness, "judged": fitness, "rule": rule, "try": k, "alpha": None, "trials": int(trials)}
    if rule in BOUND_RULES:
        worsts = group_worsts(scores, ev.exp.trials)
        if len(worsts) < 2:
            raise ValueError(f"the {rule} rule needs at least 2 groups of {ev.exp.trials} trials, got {trials}")
        out["judged"], out["alpha"] = level_bound(worsts, k)
    return out


def level_bound(worsts, k: int) -> tuple[float, float]:
    """The ``bound`` rule's value for a stage's ``k``-th try from its groups' worsts (≥ 2):
    (mean − t(1 − α_k; g − 1) · sd / √g, α_k = ``level_alpha(k)``)."""
    w = np.asarray(worsts, float)
    a = level_alpha(k)
    return float(w.mean() - t_upper(a, len(w) - 1) * w.std(ddof=1) / math.sqrt(len(w))), a


BEST_STREAM = 0x62657374
"""Mixed with the run's seed and the generation into the trials a challenger that beat the
run's best is stated on (``challenge``), so they are its own and the run's RNG, and so its
populations, do not depend on the challenges."""


CHALLENGE_STREAM = 0x636861
"""Mixed with the run's seed and the generation into the trials of a challenge's second round
(``challenge``'s ``more``), so the run's RNG, and so its populations, do not depend on it."""


def _paired_scores(ev, executor, individual: int, incumbent: str, seeds) -> np.ndarray:
    """(2, len(seeds)) trial scores of the champion and the best on the same ``seeds``."""
    out = len(ev.population)
    specs = [(individual, t, int(s)) for t, s in enumerate(seeds)] + [(out, t, int(s)) for t, s in enumerate(seeds)]
    job = _job(ev, specs)
    job = dataclasses.replace(job, genotypes=(*job.genotypes, incumbent))
    scores, _ = executor.evaluate(job)
    return np.asarray(scores, float).reshape(2, len(seeds))


def challenge(ev, executor, individual: int, incumbent: str, seeds: np.ndarray,
              by: str = "mean", more=None) -> tuple[float, float, int]:
    """This generation's champion (population index ``individual``) and the run's best
    (``incumbent``, genotype JSON) on the same fresh ``seeds``, paired: their mean trial scores
    (``by="mean"``) or their ``fresh_fitness`` on them (``by="fitness"``, the level's scale), and
    the trials each was scored on. With ``more`` (seeds; ``Experiment.challenge_trials``) a
    champion that scores higher on ``seeds`` is scored with the best on ``more`` too, and both
    scores are then over all the trials: a second round, so that one lucky round of few trials
    does not unseat a better best."""
    s = _paired_scores(ev, executor, individual, incumbent, seeds)

    def scored(x):
        v = float(fresh_fitness(x, ev.exp.trials) if by == "fitness" else np.mean(x))
        return v if math.isfinite(v) else -math.inf

    a, b = scored(s[0]), scored(s[1])
    if more is not None and len(more) and a > b:
        s = np.concatenate([s, _paired_scores(ev, executor, individual, incumbent, more)], axis=1)
        a, b = scored(s[0]), scored(s[1])
    return a, b, s.shape[1]


def stream_seeds(ev, generation: int, stream: int, n: int) -> np.ndarray:
    """``n`` trial seeds of (run seed, ``generation``, ``stream``), apart from the run's RNG."""
    return np.random.default_rng([int(ev.exp.seed), int(generation), stream]).integers(
        0, 2**63 - 1, size=n, dtype=np.int64)


def best_file_info(best: dict, exp, scene, robot, network) -> dict:
    """The ``info`` object of ``best.json`` (module docstring)."""
    stated = best.get("reevaluated")
    info = {
        "what": "best re-evaluated individual" if stated else "best noisy fitness (not re-evaluated)",
        "score": ({**stated, "fitness": exp.task or exp.fitness} if stated else None),
        "selection": {"noisy_fitness": best["fitness"], "reevaluated_mean": best.get("selected_on"),
                      "reevaluated_trials": best.get("selection_trials"),
                      **({"beat": best["beat"]} if "beat" in best else {}),
                      **({"standing": best["standing"]} if "standing" in best else {}),
                      **({"standing_on": best["standing_on"]} if "standing_on" in best else {}),
                      **({"level_confirmed": best["level_confirmed"]} if "level_confirmed" in best else {})},
        "generation": best["generation"], "individual": best["individual"], "run_seed": exp.seed,
        "fitness": exp.fitness, "task": exp.task, "scene": scene.name,
        "config": {"experiment": exp.to_dict(), "robot": dict(robot.__dict__), "network": dict(network.__dict__),
                   "scene": scene.to_dict()},
    }
    return info
