"""The small statistics the reports and ``rig run`` state: intervals and tests that could refute a claim.

- ``mean_interval``: a mean with its Student-t 95 % confidence interval (trials of one
  genotype are independent, so t applies).
- ``bootstrap_interval``: a percentile bootstrap 95 % interval of a mean (seeds of a
  condition; no normality assumed).
- ``permutation_test``: two unpaired groups (different seeds, or different conditions).
- ``rank_test``: the exact Mann–Whitney test of two unpaired groups (a permutation test of
  their midranks), for scores whose scale should not carry weight.
- ``paired_permutation_test``: a sign-flip test for paired samples (the same seeds early
  and late in their runs).
- ``wilson_interval``: a proportion's 95 % interval (share of seeds showing a behaviour).
- ``t_upper``: Student's t quantile for any one-sided tail (a level's confirmation bound,
  ``evolution.champions.confirm_level``).

No SciPy: the 97.5 % t quantiles are tabulated (exact to 3 decimals); ``t_upper`` inverts
the exact finite series of t's distribution for whole degrees of freedom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
import numpy as np

_T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
         11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093,
         20: 2.086, 21: 2.080, 22: 2.074, 23: 2.069, 24: 2.064, 25: 2.060, 26: 2.056, 27: 2.052, 28: 2.048,
         29: 2.045, 30: 2.042, 40: 2.021, 60: 2.000, 120: 1.980}


def t975(df: int) -> float:
    """The 97.5 % quantile of Student's t with ``df`` degrees of freedom (two-sided 95 %)."""
    if df < 1:
        raise ValueError("a t interval needs at least two samples")
    if df in _T975:
        return _T975[df]
    if df > 120:
        return 1.960 + (1.980 - 1.960) * 120 / df
    lo = max(k for k in _T975 if k < df)
    hi = min(k for k in _T975 if k > df)
    w = (1 / df - 1 / hi) / (1 / lo - 1 / hi)  # interpolate in 1/df, where t is nearly linear
    return _T975[hi] + w * (_T975[lo] - _T975[hi])


def t_tail(t: float, df: int) -> float:
    """P(T > t) for Student's t with whole ``df`` ≥ 1 degrees of freedom, ``t`` ≥ 0: the
    exact finite series of Abramowitz & Stegun 26.7.3–4 for A(t|df) = P(|T| < t)."""
    if isinstance(df, bool) or not isinstance(df, int) or df < 1:
        raise ValueError(f"degrees of freedom must be a whole number >= 1, got {df!r}")
    theta = math.atan(t / math.sqrt(df))
    s, c = math.sin(theta), math.cos(theta)
    if df % 2:  # odd: (2/π)[θ + sinθ (cosθ + 2/3 cos³θ + … + 2·4…(df−3)/(1·3…(df−2)) cos^(df−2)θ)]
        term, total = c, 0.0
        for k in range(1, (df - 1) // 2 + 1):
            total += term
            term *= c * c * (2 * k) / (2 * k + 1)
        a = 2 / math.pi * (theta + s * total)
    else:       # even: sinθ [1 + 1/2 cos²θ + 1·3/(2·4) cos⁴θ + … + 1·3…(df−3)/(2·4…(df−2)) cos^(df−2)θ]
        term, total = 1.0, 0.0
        for k in range(df // 2):
            total += term
            term *= c * c * (2 * k + 1) / (2 * k + 2)
        a = s * total
    return (1.0 - a) / 2


def t_upper(alpha: float, df: int) -> float:
    """The t with P(T > t) = ``alpha`` (0 < alpha ≤ 1/2) for Student's t with ``df``
    degrees of freedom, by bisection on ``t_tail`` (to 1e-9; alpha down to about 1e-12)."""
    if not 0 < alpha <= 0.5:
        raise ValueError(f"alpha must lie in (0, 0.5], got {alpha!r}")
    lo, hi = 0.0, 1.0
    while t_tail(hi, df) > alpha:
        lo, hi = hi, 2 * hi
    while hi - lo > 1e-9 * max(1.0, hi):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if t_tail(mid, df) > alpha else (lo, mid)
    return (lo + hi) / 2


@dataclass(frozen=True)
class Interval:
    """A mean, its 95 % interval [lo, hi], the standard deviation and the sample size."""

    mean: float
    lo: float
    hi: float
    sd: float
    n: int

    def contains(self, x: float) -> bool:
        return self.lo <= x <= self.hi

    def text(self, digits: int = 3) -> str:
        return f"{self.mean:.{digits}g} [{self.lo:.{digits}g}, {self.hi:.{digits}g}]"


def mean_interval(xs) -> Interval:
    """Mean and Student-t 95 % interval of independent samples ``xs`` (n ≥ 2)."""
    x = np.asarray(list(xs), float)
    if len(x) < 2:
        raise ValueError("a confidence interval needs at least two samples")
    m, sd = float(x.mean()), float(x.std(ddof=1))
    h = t975(len(x) - 1) * sd / math.sqrt(len(x))
    return Interval(m, m - h, m + h, sd, len(x))


def welch_difference(a: Interval, b: Interval) -> Interval:
    """The difference of two independent samples' means, ``a.mean − b.mean``, with its
    Welch 95 % interval (Student t on the Welch–Satterthwaite degrees of freedom, rounded
    down); ``sd`` is the difference's standard error, ``n`` those degrees of freedom. Two
    samples of one robot's trial scores agree when the interval holds 0. (Whether one
    sample's mean falls inside the other's interval is not that test: with both means
    noisy it fails more often than 5 % of the time.)"""
    va, vb = a.sd ** 2 / a.n, b.sd ** 2 / b.n
    se = math.sqrt(va + vb)
    d = a.mean - b.mean
    if se == 0.0:
        return Interval(d, d, d, 0.0, a.n + b.n - 2)
    df = (va + vb) ** 2 / (va ** 2 / (a.n - 1) + vb ** 2 / (b.n - 1))
    df = max(1, int(math.floor(df)))
    h = t975(df) * se
    return Interval(d, d - h, d + h, se, df)


def bootstrap_interval(xs, rounds: int = 4000, seed: int = 0) -> Interval:
    """Mean and percentile-bootstrap 95 % interval of the mean of ``xs``."""
    x = np.asarray(list(xs), float)
    if len(x) == 0:
        raise ValueError("no samples")
    sd = float(x.std(ddof=1)) if len(x) > 1 else 0.0
    if len(x) == 1:
        return Interval(float(x[0]), float(x[0]), float(x[0]), 0.0, 1)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(rounds, len(x)))].mean(axis=1)
    lo, hi = np.quantile(means, [0.025, 0.975])
    return Interval(float(x.mean()), float(lo), float(hi), sd, len(x))


def permutation_test(a, b, rounds: int = 20000, seed: int = 0) -> float:
    """Two-sided p-value that the means of unpaired ``a`` and ``b`` differ (exact when small)."""
    a, b = np.asarray(list(a), float), np.asarray(list(b), float)
    pooled = np.concatenate([a, b])
    obs = abs(a.mean() - b.mean())
    n = len(a)
    if math.comb(len(pooled), n) <= rounds:
        idx = np.arange(len(pooled))
        diffs = []
        for c in combinations(idx, n):
            m = np.zeros(len(pooled), bool)
            m[list(c)] = True
            diffs.append(abs(pooled[m].mean() - pooled[~m].mean()))
        diffs = np.array(diffs)
    else:
        rng = np.random.default_rng(seed)
        diffs = np.array([abs(np.subtract(*[x.mean() for x in np.split(rng.permutation(pooled), [n])]))
                          for _ in range(rounds)])
    return float((diffs >= obs - 1e-12).mean())


def rank_test(a, b, rounds: int = 20000, seed: int = 0) -> float:
    """Two-sided p-value of the Mann–Whitney test of unpaired ``a`` and ``b``: the permutation
    test of their ranks in the pooled sample (ties share their mean rank); exact when small."""
    a, b = list(a), list(b)
    pooled = sorted(a + b)
    first = {}
    for i, v in enumerate(pooled):
        first.setdefault(v, i)
    rank = {v: first[v] + 1 + (pooled.count(v) - 1) / 2 for v in first}
    return permutation_test([rank[v] for v in a], [rank[v] for v in b], rounds, seed)


def paired_permutation_test(a, b, rounds: int = 20000, seed: int = 0) -> float:
    """Two-sided p-value that paired ``a`` and ``b`` differ in mean: each pair's difference
    has its sign flipped at random (exact over all 2^n flips when n ≤ 14)."""
    d = np.asarray(list(a), float) - np.asarray(list(b), float)
    if len(d) == 0:
        raise ValueError("no pairs")
    obs = abs(d.mean())
    if len(d) <= 14:
        signs = np.array([[1 - 2 * ((k >> i) & 1) for i in range(len(d))] for k in range(2 ** len(d))])
    else:
        signs = np.random.default_rng(seed).choice([-1, 1], size=(rounds, len(d)))
    null = np.abs((signs * d).mean(axis=1))
    return float((null >= obs - 1e-12).mean())


def wilson_interval(k: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a proportion k/n (sensible at 0/n and n/n)."""
    if n == 0:
        return 0.0, 1.0
    z = 1.959964
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
