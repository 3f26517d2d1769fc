"""Harvey's SAGA operators (paper §4.1, §5): linear rank selection, the SAGA crossover
for variable-length chromosomes, fixed-length crossover for the optics, bit mutation.

Chromosomes here are numpy uint8 arrays of 0/1. Every operator takes its
``numpy.random.Generator`` explicitly.

SAGA crossover (Harvey 1992): a random cut is made in the first parent; in the
second parent the cut is the one that maximises the longest common subsequence of the
two left-hand parts plus that of the two right-hand parts. The child is the first
parent's left part joined to the second's right part. Matching the cut this way keeps
homologous material aligned, so a child's length stays close to its parents' and
changes only gradually; two identical parents give that parent back.

Two framings of that crossover (``CROSSOVERS``): ``"gene"`` (the default,
``gene_crossover``) cuts only at gene boundaries of both parents and matches the cut
by the LCS over whole genes, so a child's genes are a left part of one parent's and a
right part of the other's: it never holds a link found in neither parent (paper §4.1:
length changes gradually, and so does the network). ``"bit"`` (``saga_crossover``)
cuts at any bit and matches over bits, Harvey's string-level operator; a cut inside a
gene shifts the reading frame of the second parent's part and can make many new links.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def linear_rank_weights(n: int, pressure: float = 2.0) -> np.ndarray:
    """Selection probabilities by rank (index 0 = worst, n−1 = best), linear ranking.

    The best's expected number of offspring is ``pressure``, the worst's 2 − pressure;
    with pressure 2 the fittest is twice as likely to breed as the median (§5).
    """
    if not 1.0 <= pressure <= 2.0:
        raise ValueError(f"selection pressure must be in [1, 2], got {pressure}")
    if n == 1:
        return np.ones(1)
    r = np.arange(n, dtype=float)
    expected = (2.0 - pressure) + 2.0 * (pressure - 1.0) * r / (n - 1)
    return expected / n


def rank_select(fitness: np.ndarray, count: int, rng: np.random.Generator, pressure: float = 2.0) -> np.ndarray:
    """Indices of ``count`` parents drawn with linear-ranking probabilities.

    Ties in fitness are ranked by a random permutation, so equal individuals share
    their chances; NaN ranks as the worst.
    """
    f = np.nan_to_num(np.asarray(fitness, dtype=float), nan=-np.inf)
    order = np.lexsort((rng.permutation(len(f)), f))  # ascending: worst first
    p = linear_rank_weights(len(f), pressure)
    return order[rng.choice(len(f), size=count, p=p)]


@njit(cache=True)
def _lcs_prefix_row(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """LCS(a, b[:j]) for every j = 0..len(b) (one DP table, last row)."""
    m = b.shape[0]
    prev = np.zeros(m + 1, dtype=np.int32)
    cur = np.zeros(m + 1, dtype=np.int32)
    for i in range(a.shape[0]):
        ai = a[i]
        cur[0] = 0
        for j in range(1, m + 1):
            if b[j - 1] == ai:
                cur[j] = prev[j - 1] + 1
            else:
                cur[j] = prev[j] if prev[j] > cur[j - 1] else cur[j - 1]
        prev, cur = cur, prev
    return prev.copy()


def matching_cut(a: np.ndarray, cut: int, b: np.ndarray) -> tuple[int, int]:
    """The cut in ``b`` that best matches ``cut`` in ``a``, and the match score.

    Score(j) = LCS(a[:cut], b[:j]) + LCS(a[cut:], b[j:]). Ties go to the j nearest
    ``cut`` (then the smaller), so lengths change as little as the match allows.
    """
    left = _lcs_prefix_row(a[:cut], b)
    right = _lcs_prefix_row(a[cut:][::-1].copy(), b[::-1].copy())[::-1]
    score = left + right
    best = score.max()
    ties = np.flatnonzero(score == best)
    j = int(ties[np.argmin(np.abs(ties - cut))])
    return j, int(best)


def saga_crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One child of variable-length parents ``a`` and ``b`` by SAGA crossover."""
    cut = int(rng.integers(0, len(a) + 1))
    j, _ = matching_cut(a, cut, b)
    return np.concatenate([a[:cut], b[j:]]).astype(np.uint8)


def gene_tokens(bits: np.ndarray, gene_bits: int = 12) -> np.ndarray:
    """The whole genes of a chromosome as integers (a trailing partial gene left out)."""
    n = len(bits) // gene_bits
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    weights = 1 << np.arange(gene_bits - 1, -1, -1, dtype=np.int64)
    return bits[: n * gene_bits].astype(np.int64).reshape(n, gene_bits) @ weights


def gene_crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, gene_bits: int = 12) -> np.ndarray:
    """One child by gene-framed SAGA crossover: a random gene boundary in ``a``, the gene
    boundary in ``b`` that maximises the LCS over genes on both sides; the child is
    ``a``'s genes before the cut and ``b``'s from its cut on (with ``b``'s trailing bits)."""
    ga, gb = gene_tokens(a, gene_bits), gene_tokens(b, gene_bits)
    cut = int(rng.integers(0, len(ga) + 1))
    j, _ = matching_cut(ga, cut, gb)
    return np.concatenate([a[: cut * gene_bits], b[j * gene_bits:]]).astype(np.uint8)


CROSSOVERS = {"gene": gene_crossover, "bit": saga_crossover}
"""Network crossover by framing name (the experiment's ``crossover_framing``)."""


def one_point_crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Fixed-length one-point crossover (the optics chromosome)."""
    if len(a) != len(b):
        raise ValueError("one-point crossover needs parents of equal length")
    cut = int(rng.integers(0, len(a) + 1))
    return np.concatenate([a[:cut], b[cut:]]).astype(np.uint8)


def mutate(bits: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
    """Flip each bit independently with probability ``rate``."""
    flips = rng.random(len(bits)) < rate
    return np.where(flips, 1 - bits, bits).astype(np.uint8)


def per_bit_rate(bits_per_genotype: float, genotype_length: int) -> float:
    """Per-bit mutation probability giving ``bits_per_genotype`` expected flips."""
    return min(1.0, bits_per_genotype / max(genotype_length, 1))
