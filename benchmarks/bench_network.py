"""Network robot-steps per second: a batch of 160 networks (40 individuals × 4 trials),
~100 iterations per step, numba vs numpy (median of repeats, one core).

    /work/venv/bin/python benchmarks/bench_network.py [--repeats 7] [--steps 50] [--json out.json]

Network sets: "typical" — the 12 fixed units of a two-eyed robot, 4 hidden units and 30
distinct random links (24 normal, 6 veto); "random-30" and "random-60" — decoded random
chromosomes of 30 and 60 genes (generation-0 genotypes). A robot-step is one
``NetworkBatch.step``: sensor values in, ~100 synchronous updates with noise (the
random draws included), motor signals out. Units that cannot reach a motor are dropped
when the batch is built, so the kept units and links per robot are printed too.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from controller import Network, NetworkBatch, NetworkParams, decode_network, random_network_bits

ROBOTS = 160


def typical_networks(rng: np.random.Generator, n: int = ROBOTS, hidden: int = 4, links: int = 30,
                     vetoes: int = 6) -> list[Network]:
    """Random networks of the typical evolved size (12 fixed units + ``hidden``, ``links`` links)."""
    units = 12 + hidden
    nets = []
    for _ in range(n):
        pairs: set[tuple[int, int]] = set()
        while len(pairs) < links:
            pairs.add((int(rng.integers(units)), int(rng.integers(units))))
        order = sorted(pairs)
        rng.shuffle(order)
        nets.append(Network.build(2, order[vetoes:], order[:vetoes], hidden=hidden))
    return nets


def chromosome_networks(rng: np.random.Generator, genes: int, n: int = ROBOTS) -> list[Network]:
    return [decode_network(random_network_bits(rng, genes), 2) for _ in range(n)]


def network_rate(nets: list[Network], backend: str, params: NetworkParams | None = None,
                 steps: int = 50, repeats: int = 7) -> float:
    """Median robot-steps per second of ``NetworkBatch.step`` over ``repeats`` runs of ``steps``."""
    rng = np.random.default_rng(0)
    n = len(nets)
    touch = (rng.random((steps, n, 6)) < 0.1).astype(float)
    eyes = rng.random((steps, n, 2))
    batch = NetworkBatch(nets, params or NetworkParams(), backend)
    batch.reset(np.random.default_rng(1))
    batch.step(touch[0], eyes[0])          # compile / load the cached kernel
    rates = []
    for rep in range(repeats):
        batch.reset(np.random.default_rng(rep))
        t0 = time.perf_counter()
        for t in range(steps):
            batch.step(touch[t], eyes[t])
        rates.append(n * steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def network_size(nets: list[Network]) -> dict:
    batch = NetworkBatch(nets)
    a = batch._arrays
    return {"units": float(np.mean([n.n_units for n in nets])), "links": float(np.mean([n.n_links for n in nets])),
            "kept_units": batch.n_units.mean(), "kept_links": (a["e_src"].size + a["v_src"].size) / len(nets)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--json", help="also write the figures to this JSON file")
    args = ap.parse_args()
    rng = np.random.default_rng(42)
    sets = {"typical": typical_networks(rng), "random-30": chromosome_networks(rng, 30),
            "random-60": chromosome_networks(rng, 60)}
    results = {}
    print(f"{ROBOTS} robots, ~100 iterations per step, median of {args.repeats} x {args.steps} steps")
    print(f"{'networks':10} {'units':>6} {'links':>6} {'kept u':>7} {'kept l':>7}   "
          f"{'numba':>10} {'numba quiet':>12} {'numpy':>9}  robot-steps/s")
    for name, nets in sets.items():
        size = network_size(nets)
        fast = network_rate(nets, "numba", steps=args.steps, repeats=args.repeats)
        quiet = network_rate(nets, "numba", NetworkParams(noise=0.0), steps=args.steps, repeats=args.repeats)
        slow = network_rate(nets, "numpy", steps=max(args.steps // 5, 3), repeats=max(args.repeats // 2, 3))
        results[name] = dict(size, numba=fast, numba_noise_off=quiet, numpy=slow)
        print(f"{name:10} {size['units']:6.1f} {size['links']:6.1f} {size['kept_units']:7.1f} {size['kept_links']:7.1f}   "
              f"{fast:10,.0f} {quiet:12,.0f} {slow:9,.0f}  (numba {fast / slow:.0f}x numpy)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"benchmark": "network", "robots": ROBOTS, "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
