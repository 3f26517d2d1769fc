"""One generation's breeding: rank selection, SAGA crossover and mutation (paper §5).

The network and optics chromosomes are crossed and mutated separately: each child
takes its network from a SAGA crossover of its two parents' networks (gene-framed by
default, ``framing="bit"`` for the bit-level variant; ``evolution.saga``) and its optics
from a one-point crossover of their optics, then every bit of both is flipped with the
per-bit probability that gives ``mutation`` expected flips over the whole genotype.
With ``hold_count`` (``Experiment.hold_receptor_count``) a genetic-count optics chromosome's
count bits (``evolution.genotype.COUNT_FIELD``) are put back after mutation: the same random
draws, no flip there. Crossover still takes them from a parent, so a population whose
genotypes all share one receptor count keeps it. With ``hold_optics``
(``Experiment.hold_optics``) the whole optics chromosome is put back after mutation, again with the
same draws: a population whose genotypes all share one set of eyes keeps them exactly.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from evolution.genotype import COUNT_FIELD, OPTICS_BITS, Genotype
from evolution.saga import CROSSOVERS, mutate, one_point_crossover, per_bit_rate, rank_select


def _bits(s: str) -> np.ndarray:
    return (np.frombuffer(s.encode("ascii"), dtype=np.uint8) - 48).astype(np.uint8)


def _str(b: np.ndarray) -> str:
    return (b.astype(np.uint8) + 48).tobytes().decode("ascii")


def make_child(a: Genotype, b: Genotype, rng: np.random.Generator, *, crossover: float, mutation: float,
               framing: str = "gene", hold_count: bool = False, hold_optics: bool = False) -> Genotype:
    na, nb = _bits(a.network), _bits(b.network)
    oa, ob = _bits(a.optics), _bits(b.optics)
    if rng.random() < crossover:
        net = CROSSOVERS[framing](na, nb, rng)
        opt = one_point_crossover(oa, ob, rng) if len(oa) == len(ob) and len(oa) else oa.copy()
    else:
        net, opt = na.copy(), oa.copy()
    rate = per_bit_rate(mutation, len(net) + len(opt))
    net = mutate(net, rate, rng)
    crossed, opt = opt, mutate(opt, rate, rng)
    if hold_optics:
        opt = crossed
    elif hold_count and len(opt) > OPTICS_BITS:
        opt[COUNT_FIELD] = crossed[COUNT_FIELD]
    return dataclasses.replace(a, network=_str(net), optics=_str(opt), framing=framing)


def next_generation(
    population: Sequence[Genotype],
    fitness: np.ndarray,
    rng: np.random.Generator,
    *,
    crossover: float = 1.0,
    mutation: float = 1.0,
    pressure: float = 2.0,
    elitism: int = 0,
    framing: str = "gene",
    hold_count: bool = False,
    hold_optics: bool = False,
) -> list[Genotype]:
    """The next population, the same size: ``elitism`` best kept, the rest bred with the
    network crossover of ``framing`` ("gene" or "bit", ``evolution.saga.CROSSOVERS``),
    receptor counts held by mutation with ``hold_count``, the whole optics with ``hold_optics``."""
    if framing not in CROSSOVERS:
        raise ValueError(f"crossover framing must be one of {', '.join(CROSSOVERS)}, got {framing!r}")
    n = len(population)
    f = np.nan_to_num(np.asarray(fitness, dtype=float), nan=-np.inf)
    elite = [population[i] for i in np.argsort(-f, kind="stable")[:elitism]]
    parents = rank_select(f, 2 * (n - elitism), rng, pressure).reshape(-1, 2)
    children = [make_child(population[i], population[j], rng, crossover=crossover, mutation=mutation, framing=framing,
                           hold_count=hold_count, hold_optics=hold_optics)
                for i, j in parents]
    return elite + children
