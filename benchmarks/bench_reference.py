"""The plain scalar reference robot-step and neat-python's network as peers (robot-steps/s).

    /work/venv/bin/python benchmarks/bench_reference.py [--repeats 5]

- reference: one robot, one ray, one unit at a time — ``controller.reference.reference_step``
  (the unit model over Python lists, noise on: the iteration count and ε from the robot's
  own streams) and ``sim.reference.ref_robot_step`` (rates, drive, walls, touch and the
  32 rays of two 4×4 receptors cast one by one, noise on), in the paper's room;
- peer: neat-python's ``RecurrentNetwork`` (``pip install neat-python``, the ``bench``
  extra) doing only the network part of a robot-step: a net of the same size (every
  link of the typical evolved network, unit weights, the units' clipped-linear transfer
  as its activation) activated 100 times. neat has no unit noise; it is not added.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from bench_network import typical_networks
from controller import Network, NetworkParams, noise_table
from controller.reference import reference_step
from controller.units import draw_iterations, stream_codes
from rig.interface import Optics, robot_keys, stream_normals
from rig.scene import cylinder
from sim import SimParams
from sim.reference import ref_robot_step


def reference_rate(robots: int = 4, steps: int = 10, repeats: int = 5) -> list[float]:
    """Robot-steps/s of the scalar reference: ``robots`` robots stepped one after another."""
    rng = np.random.default_rng(7)
    nets = typical_networks(rng, robots)
    p, params, scene = NetworkParams(), SimParams(), cylinder()
    optics = Optics.paired(math.pi / 2, math.pi / 5)
    table = noise_table(p).tolist()
    keys = robot_keys(list(range(robots)), robots)
    rig_keys = robot_keys(list(range(100, 100 + robots)), robots)
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i, net in enumerate(nets):
            k, rk = keys[i:i + 1], rig_keys[i:i + 1]
            pose, state = (0.1 * i, -0.05 * i, 0.3 * i), [0.0] * net.n_units
            touch, eyes = [0.0] * 6, [0.5, 0.5]
            for t in range(steps):
                iters = int(draw_iterations(k, 2 * t, p)[0])
                codes = stream_codes(k, 2 * t + 1, np.array([iters * net.n_units]))
                eps = [[table[c] for c in codes[it * net.n_units:(it + 1) * net.n_units]] for it in range(iters)]
                state, out = reference_step(net, state, touch, eyes, iters, p, noise=eps)
                motors = (out[0] - out[1], out[2] - out[3])
                w, h, b, e = (stream_normals(rk, 4 * t + j, c)[0] for j, c in enumerate((2, 1, 1, 2)))
                pose, touch, eyes = ref_robot_step(scene, pose, motors, optics.acceptance, optics.directions, 4,
                                                   params, ((w[0], w[1]), h[0], b[0], e))
        rates.append(robots * steps / (time.perf_counter() - t0))
    return rates


class PeerMissing(RuntimeError):
    """neat-python is not installed (or its API is not the one expected)."""


def neat_network(net: Network, p: NetworkParams):
    """neat-python's RecurrentNetwork with ``net``'s units and links (unit weights; the
    clipped-linear transfer (x - lower)·gain as bias + response·x, clipped to [0, 1])."""
    try:
        from neat.aggregations import sum_aggregation
        from neat.nn.recurrent import RecurrentNetwork
    except ImportError as e:
        raise PeerMissing(f"neat-python is not installed ({e}); pip install neat-python") from None

    def key(u: int) -> int:                 # neat numbers inputs -1, -2, ... and other nodes 0, 1, ...
        return -(u + 1) if u < net.n_inputs else u - net.n_inputs

    def transfer(z: float) -> float:
        return 0.0 if z < 0.0 else 1.0 if z > 1.0 else z

    links: dict[int, list[tuple[int, float]]] = {}
    for s, d in zip(np.concatenate([net.normal_src, net.veto_src]), np.concatenate([net.normal_dst, net.veto_dst])):
        links.setdefault(key(int(d)), []).append((key(int(s)), 1.0))
    evals = [(node, transfer, sum_aggregation, -p.lower * p.gain, p.gain, inputs) for node, inputs in links.items()]
    try:
        return RecurrentNetwork([key(u) for u in range(net.n_inputs)], [key(u) for u in net.output_units], evals)
    except TypeError as e:
        raise PeerMissing(f"neat-python's RecurrentNetwork(inputs, outputs, node_evals) API differs: {e}") from None


def neat_version() -> str:
    try:
        from importlib.metadata import version
        return version("neat-python")
    except Exception:  # noqa: BLE001 - only informative
        return "unknown"


def neat_rate(nets_count: int = 20, repeats: int = 5, activations: int = 100) -> list[float]:
    """Robot-steps/s of neat-python's network part: ``activations`` per robot-step."""
    p = NetworkParams()
    nets = [neat_network(n, p) for n in typical_networks(np.random.default_rng(8), nets_count)]
    rng = np.random.default_rng(9)
    inputs = [list(x) for x in np.concatenate([(rng.random((nets_count, 6)) < 0.1), rng.random((nets_count, 2))],
                                              axis=1).tolist()]
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for net, x in zip(nets, inputs):
            for _ in range(activations):
                net.activate(x)
        rates.append(nets_count / (time.perf_counter() - t0))
    return rates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    print(f"scalar reference: {statistics.median(reference_rate(repeats=a.repeats)):,.1f} robot-steps/s")
    try:
        print(f"neat-python {neat_version()} RecurrentNetwork, network only: "
              f"{statistics.median(neat_rate(repeats=a.repeats)):,.1f} robot-steps/s")
    except PeerMissing as e:
        print(f"neat-python peer skipped: {e}")


if __name__ == "__main__":
    main()
