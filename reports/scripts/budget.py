"""What budget would a target take? The reach rate of an arm's seeds, and what it projects.

    python reports/scripts/budget.py PREFIX [--from 1000] [--target 6] [--at 3000,4000,5000]

Reads each seed's record ``reports/curriculum/runs/PREFIX-sN/grouped.json`` (its ``reached_at``
and its ``generations``; a continued arm's record holds every generation since its source's
generation 0, and a seed that had reached its level is copied into it). Each seed is at risk
from generation ``--from`` until it reached the level (an event) or its run ended: the events
over the seed-generations at risk are the reach rate, λ, with its exact 95 % Poisson interval
(Garwood: the χ² quantiles, found here by bisection on the Poisson sum). A seed that reached the
level before ``--from`` counts as reached and is not at risk.

Then the projection, under the model that each unreached seed reaches the level at the same
constant rate, independently: a seed at generation g reaches it by generation G with
probability 1 − exp(−λ·(G − g)), and the count of seeds reached by G is the seeds reached so far
plus a sum of those Bernoulli variables (its distribution computed exactly). For each ``--at``
G it prints the expected count and P(count ≥ ``--target``) at λ and at its interval's ends.

What it is not: a test of the model. Rates differ between lineages (some never find what the
level asks), and a lineage's chance may grow or fall with its generations; the line "earlier"
sets the events before ``--from`` against those after, as a check on the constant rate where
it can be made (the conditional binomial test: given all the events, the chance that as many
fell after ``--from`` as did, with the exposure as the weights). Read the projection as what
the arm's own record implies if its past rate holds, not as a forecast.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

RUNS = Path(__file__).resolve().parent.parent / "curriculum" / "runs"


def poisson_cdf(k: int, mu: float) -> float:
    """P(X ≤ k) for X ~ Poisson(mu)."""
    if mu <= 0:
        return 1.0
    term = total = math.exp(-mu)
    for i in range(1, k + 1):
        term *= mu / i
        total += term
    return min(1.0, total)


def poisson_interval(k: int, alpha: float = 0.05) -> tuple[float, float]:
    """The exact (Garwood) two-sided interval for a Poisson mean from ``k`` events."""
    def solve(f, lo: float, hi: float) -> float:   # f increasing in mu on [lo, hi], root by bisection
        for _ in range(200):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
        return (lo + hi) / 2
    top = 10.0 * (k + 10)
    lower = 0.0 if k == 0 else solve(lambda mu: (1 - alpha / 2) - poisson_cdf(k - 1, mu), 0.0, top)
    upper = solve(lambda mu: alpha / 2 - poisson_cdf(k, mu), 0.0, top)
    return lower, upper


def count_distribution(already: int, probs: list[float]) -> list[float]:
    """P(count = c) for c = 0 … already + len(probs): ``already`` sure, each of ``probs`` a Bernoulli."""
    dist = [0.0] * already + [1.0]
    for p in probs:
        nxt = [0.0] * (len(dist) + 1)
        for c, q in enumerate(dist):
            nxt[c] += q * (1 - p)
            nxt[c + 1] += q * p
        dist = nxt
    return dist


def exposure(recs: dict[int, dict], start: int) -> dict:
    """From seed → record: the events at or after ``start``, the seed-generations at risk from
    ``start``, the seeds reached before it, and each unreached seed's generation; and the same
    before ``start`` (from 0) for the check."""
    events, at_risk, before, early_events, early_risk, open_seeds = 0, 0, 0, 0, 0, {}
    for s, r in recs.items():
        reached, end = r.get("reached_at"), int(r.get("generations", 0))
        stop = reached if reached is not None else end
        early_risk += min(stop, start)
        if reached is not None and reached < start:
            before += 1
            early_events += 1
            continue
        at_risk += max(0, stop - start)
        if reached is not None:
            events += 1
        else:
            open_seeds[s] = end
    return {"events": events, "at_risk": at_risk, "before": before, "open": open_seeds,
            "early_events": early_events, "early_risk": early_risk}


def binomial_tail(k: int, n: int, p: float) -> float:
    """P(X ≥ k) for X ~ Binomial(n, p)."""
    return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k, n + 1))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("prefix", help="the runs' directory prefix under reports/curriculum/runs (PREFIX-sN)")
    p.add_argument("--from", dest="start", type=int, default=0, help="first generation at risk [0]")
    p.add_argument("--target", type=int, default=6, help="the seeds the target asks for [6]")
    p.add_argument("--at", default="", help="generations to project to, comma-separated [none]")
    p.add_argument("--runs", type=Path, default=RUNS, help="where the runs are [reports/curriculum/runs]")
    a = p.parse_args(argv)
    try:
        ats = [int(x) for x in a.at.split(",") if x.strip()]
    except ValueError:
        sys.exit(f"error: --at takes generations, comma-separated (got {a.at!r})")
    if a.start < 0 or a.target < 0 or any(g < 0 for g in ats):
        sys.exit("error: --from, --target and --at must not be negative")
    dirs = sorted(a.runs.glob(f"{a.prefix}-s*"))
    recs = {}
    for d in dirs:
        tail = d.name.rsplit("-s", 1)[1]
        if not tail.isdigit() or not (d / "grouped.json").exists():
            continue
        try:
            recs[int(tail)] = json.loads((d / "grouped.json").read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as e:
            sys.exit(f"error: {d / 'grouped.json'}: {e}")
    if not recs:
        sys.exit(f"error: no runs {a.runs / a.prefix}-sN/grouped.json")
    e = exposure(recs, a.start)
    n = len(recs)
    reached = e["before"] + e["events"]
    print(f"{a.prefix}: {n} seeds, {reached} reached the level ({e['before']} before generation {a.start})")
    if e["at_risk"] == 0:
        print(f"no seed-generations at risk from generation {a.start}")
        return
    lo, hi = poisson_interval(e["events"])
    lam, lam_lo, lam_hi = (e["events"] / e["at_risk"], lo / e["at_risk"], hi / e["at_risk"])
    print(f"from generation {a.start}: {e['events']} reaches over {e['at_risk']} seed-generations at risk: "
          f"{1e4 * lam:.2f} per 10,000 seed-generations [exact 95 % {1e4 * lam_lo:.2f}, {1e4 * lam_hi:.2f}]; "
          f"per seed per 500 generations {1 - math.exp(-500 * lam):.1%} [{1 - math.exp(-500 * lam_lo):.1%}, "
          f"{1 - math.exp(-500 * lam_hi):.1%}]")
    if a.start > 0 and e["early_risk"] > 0:
        total = e["early_events"] + e["events"]
        w = e["at_risk"] / (e["at_risk"] + e["early_risk"])
        pv = binomial_tail(e["events"], total, w) if total else 1.0
        print(f"earlier: {e['early_events']} reaches over {e['early_risk']} seed-generations before {a.start}; "
              f"given the {total}, as many or more after {a.start} by exposure alone: p = {pv:.3g} (one-sided)")
    for g in ats:
        cells = []
        for rate in (lam, lam_lo, lam_hi):
            probs = [1 - math.exp(-rate * max(0, g - at)) for at in e["open"].values()]
            dist = count_distribution(reached, probs)
            mean = sum(c * q for c, q in enumerate(dist))
            cells.append((mean, sum(dist[a.target:])))
        (m, pt), (m_lo, pt_lo), (m_hi, pt_hi) = cells
        print(f"by generation {g}: expected {m:.1f} of {n} reached [{m_lo:.1f}, {m_hi:.1f}]; "
              f"P(at least {a.target}) = {pt:.2f} [{pt_lo:.2f}, {pt_hi:.2f}] (at λ and its interval's ends)")


if __name__ == "__main__":
    main()
