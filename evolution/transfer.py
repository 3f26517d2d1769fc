"""Sim to rig, measured: one genotype on two backends over the same trials, and the gap taken apart.

Every trial is fixed by its seed (``trial_specs``: drawn from ``--seed`` alone), which
gives its start pose and the seeds of the robot's and the network's noise on any
backend, so trial t on the sim and trial t on the gantry start alike and differ only by
what the backends do. The comparison is paired: per trial, gantry − sim (negative = the
rig scores less), with a 95 % Student-t confidence interval of the mean difference
(``paired``); where the paths part is the first step at which the two bodies' centres are
more than ``distance`` apart (``parting_steps``).

The gap taken apart (``decompose``): three ingredients — ``motion`` (the drive, its noise
and the wall model), ``eyes`` (receptors from the camera's panorama or the ray cast) and
``touch`` (the gantry's touch model or the sim's) — each from either backend, so 2³
configurations, named by the set taken from the gantry (∅ = the sim, all = the gantry).
The rigs are built by the caller (``rig transfer``; this package never imports ``sim``),
from ``rig.swap.SwapRig``. Each ingredient's share of the gap is its Shapley value over
the three (the mean, over every order of swapping them in, of the change its swap makes),
computed per trial so it has a paired CI; the shares add up to the whole gap exactly.
The one-at-a-time swaps (into the sim, and out of the gantry) are reported beside it.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from controller import NetworkParams
from evolution.episode import EpisodeSpec, run_batch
from evolution.genotype import Genotype
from rig.interface import RobotParams
from rig.scene import Scene

log = logging.getLogger(__name__)

INGREDIENTS = ("motion", "eyes", "touch")
PARTING_DISTANCE = 0.05
"""m between the two bodies' centres at which their paths count as parted (half a body radius)."""

_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
         2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t975(df: int) -> float:
    """The two-sided 95 % Student-t quantile for ``df`` degrees of freedom (table; Cornish-Fisher past 30)."""
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df ** 2)


@dataclass(frozen=True)
class Paired:
    """Mean difference ``b − a`` over paired samples with its 95 % t interval."""

    n: int
    mean_a: float
    mean_b: float
    diff: float
    half_width: float            # of the 95 % CI: diff ± half_width

    @property
    def ci(self) -> tuple[float, float]:
        return self.diff - self.half_width, self.diff + self.half_width

    @property
    def excludes_zero(self) -> bool:
        lo, hi = self.ci
        return lo > 0 or hi < 0

    def text(self, digits: int = 4) -> str:
        lo, hi = self.ci
        return f"{self.diff:.{digits}g} ± {self.half_width:.{digits}g} (95% CI [{lo:.{digits}g}, {hi:.{digits}g}], n = {self.n})"


def paired(a: np.ndarray, b: np.ndarray) -> Paired:
    """b − a, paired sample by sample; the CI is mean ± t(0.975, n−1)·s/√n (0 width for n = 1)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or a.size == 0:
        raise ValueError(f"paired samples need two equal, non-empty 1-d arrays, got {a.shape} and {b.shape}")
    d = b - a
    n = d.size
    hw = t975(n - 1) * float(d.std(ddof=1)) / math.sqrt(n) if n > 1 else math.nan
    return Paired(n, float(a.mean()), float(b.mean()), float(d.mean()), hw)


def trial_specs(trials: int, seed: int) -> list[EpisodeSpec]:
    """The trials of ``rig transfer`` with ``--seed``: trial t's seed, drawn in order (``rig run``
    draws its own from ``[seed, RUN_STREAM]``, so its trials are not a run's own)."""
    seeds = np.random.default_rng(seed).integers(0, 2**63 - 1, size=trials)
    return [EpisodeSpec(0, t, int(s)) for t, s in enumerate(seeds)]


def parting_steps(a: np.ndarray, b: np.ndarray, distance: float = PARTING_DISTANCE) -> np.ndarray:
    """Per trial, the first step t ≥ 1 at which poses (trials, T+1, 3) are more than ``distance``
    apart (centre to centre), or −1 if they never part."""
    gap = np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])
    apart = gap > distance
    return np.where(apart.any(axis=-1), np.argmax(apart, axis=-1), -1)


@dataclass
class Evaluation:
    """One genotype's trials on one configuration."""

    name: str
    scores: np.ndarray                 # (trials,)
    poses: np.ndarray                  # (trials, T+1, 3)
    seconds: float
    receptor_diff: np.ndarray | None = None   # (samples,) provider − own receptor value at the same poses

    @property
    def worst(self) -> float:
        return float(self.scores.min())


def evaluate(rig, genotype: Genotype, scene: Scene, specs: Sequence[EpisodeSpec], *, steps: int, fitness: str,
             robot: RobotParams, network: NetworkParams, task=None, name: str = "",
             distance_point: str = "centre") -> Evaluation:
    """``specs`` of ``genotype`` on ``rig`` (all at once if it drives that many, else one by one)."""
    t0 = time.perf_counter()
    own = getattr(rig, "own_eyes", None)
    if own is not None:
        rig.own_eyes.clear()
        rig.sensed_eyes.clear()
    res = run_batch(rig, scene, [genotype], list(specs), steps=steps, fitness=fitness, robot=robot, network=network,
                    record=True, task=task, distance_point=distance_point)
    poses = np.stack([e.poses for e in res.episodes])
    diff = None
    if own is not None and rig.own_eyes and len(rig.own_eyes) == len(rig.sensed_eyes):
        diff = (np.concatenate([x.reshape(-1) for x in rig.sensed_eyes])
                - np.concatenate([x.reshape(-1) for x in rig.own_eyes]))
    return Evaluation(name, np.asarray(res.scores, dtype=float), poses, time.perf_counter() - t0, diff)


@dataclass
class Transfer:
    """A genotype on the sim and the gantry, trial by trial."""

    sim: Evaluation
    gantry: Evaluation
    distance: float
    parting: np.ndarray = field(init=False)    # (trials,) first step > distance apart, −1 never

    def __post_init__(self) -> None:
        self.parting = parting_steps(self.sim.poses, self.gantry.poses, self.distance)

    @property
    def gap(self) -> Paired:
        return paired(self.sim.scores, self.gantry.scores)

    def parting_summary(self) -> str:
        p = self.parting
        parted = p[p >= 0]
        steps = self.sim.poses.shape[1] - 1
        if parted.size == 0:
            return f"the paths never part by more than {self.distance:g} m in {steps} steps"
        return (f"paths part (> {self.distance:g} m) at median step {float(np.median(parted)):g} of {steps} "
                f"(range {int(parted.min())}-{int(parted.max())}); {int((p < 0).sum())} of {p.size} trials never part")


def transfer(make_rig: Callable[[frozenset], object], genotype: Genotype, scene: Scene, specs, *, steps: int,
             fitness: str, robot: RobotParams, network: NetworkParams, distance: float = PARTING_DISTANCE,
             task=None, distance_point: str = "centre") -> Transfer:
    """``genotype`` on the sim (``make_rig(frozenset())``) and the gantry (all ingredients)."""
    kw = dict(steps=steps, fitness=fitness, robot=robot, network=network, task=task, distance_point=distance_point)
    sim = evaluate(make_rig(frozenset()), genotype, scene, specs, name="sim", **kw)
    gantry = evaluate(make_rig(frozenset(INGREDIENTS)), genotype, scene, specs, name="gantry", **kw)
    return Transfer(sim, gantry, distance)


def config_name(from_gantry: frozenset) -> str:
    """``sim``, ``gantry``, or e.g. ``sim+gantry-eyes`` for a mixed configuration."""
    if not from_gantry:
        return "sim"
    if from_gantry == frozenset(INGREDIENTS):
        return "gantry"
    return "sim+gantry-" + "+".join(i for i in INGREDIENTS if i in from_gantry)


def configurations() -> list[frozenset]:
    """The 2³ configurations, ∅ first and all last."""
    return [frozenset(c) for k in range(len(INGREDIENTS) + 1) for c in itertools.combinations(INGREDIENTS, k)]


@dataclass
class Decomposition:
    """Scores of the same trials under every configuration, and each ingredient's share."""

    runs: dict[frozenset, Evaluation]

    def _v(self, s) -> np.ndarray:
        return self.runs[frozenset(s)].scores

    @property
    def gap(self) -> Paired:
        return paired(self._v(()), self._v(INGREDIENTS))

    def shapley(self, ingredient: str) -> np.ndarray:
        """Per trial, the ingredient's Shapley value: Σ over sets S of the others of
        |S|!(n−|S|−1)!/n! · (v(S ∪ {i}) − v(S))."""
        n = len(INGREDIENTS)
        others = [i for i in INGREDIENTS if i != ingredient]
        out = np.zeros_like(self._v(()))
        for k in range(n):
            w = math.factorial(k) * math.factorial(n - k - 1) / math.factorial(n)
            for s in itertools.combinations(others, k):
                out = out + w * (self._v((*s, ingredient)) - self._v(s))
        return out

    def share(self, ingredient: str) -> Paired:
        """The ingredient's Shapley value as a paired statistic (mean over trials, 95 % CI)."""
        v = self.shapley(ingredient)
        return paired(np.zeros_like(v), v)

    def into_sim(self, ingredient: str) -> Paired:
        """The sim with only this ingredient from the gantry, against the sim."""
        return paired(self._v(()), self._v((ingredient,)))

    def out_of_gantry(self, ingredient: str) -> Paired:
        """The gantry against the gantry with only this ingredient from the sim."""
        return paired(self._v([i for i in INGREDIENTS if i != ingredient]), self._v(INGREDIENTS))


def decompose(make_rig: Callable[[frozenset], object], genotype: Genotype, scene: Scene, specs, *, steps: int,
              fitness: str, robot: RobotParams, network: NetworkParams, task=None,
              known: dict[frozenset, Evaluation] | None = None, distance_point: str = "centre") -> Decomposition:
    """Every configuration of ``configurations()`` over ``specs`` (``known`` ones reused)."""
    runs = dict(known or {})
    for c in configurations():
        if c not in runs:
            runs[c] = evaluate(make_rig(c), genotype, scene, specs, steps=steps, fitness=fitness, robot=robot,
                               network=network, task=task, name=config_name(c), distance_point=distance_point)
            log.info("%s: mean %.4g in %.1f s", config_name(c), runs[c].scores.mean(), runs[c].seconds)
    return Decomposition(runs)
