"""The plain scalar reference of a network step: one network, one unit and one link at a time.

This is the unit model of ``controller.units`` written as directly as it reads, in
plain Python over lists: the tests check the batched kernels against it bit for bit,
and ``rig bench`` times it as the baseline a batched, compiled step is measured by.
Its sums run in the kernels' order (the sensor value, then the noise ε, then the
sources in increasing unit index), so with the same ε it gives the same outputs.
"""

from __future__ import annotations

from typing import Sequence

from controller.encoding import Network
from controller.units import NetworkParams


def reference_step(net: Network, state: list[float], touch, eyes, iterations: int, p: NetworkParams,
                   noise: Sequence[Sequence[float]] | None = None) -> tuple[list[float], list[float]]:
    """One network, one step, written plainly: loops over units and links.

    ``state`` holds every unit's output (``net.n_units`` values); ``noise[i][b]``, if
    given, is ε added to unit b's input in iteration i. Returns the new state (every
    unit) and the four reported outputs.
    """
    units = net.n_units
    sensor = [0.0] * units
    for i in range(6):
        sensor[i] = float(touch[i])
    for e in range(net.n_eyes):
        sensor[6 + e] = float(eyes[e])
    normal = sorted(zip(net.normal_src.tolist(), net.normal_dst.tolist()))
    veto = list(zip(net.veto_src.tolist(), net.veto_dst.tolist()))

    def vetoed(out, b):
        return any(t == b and out[a] > p.veto for a, t in veto)

    out = list(state)
    for it in range(iterations):
        sent = [0.0 if vetoed(out, b) else out[b] for b in range(units)]
        new = []
        for b in range(units):
            total = sensor[b]
            if noise is not None:
                total += noise[it][b]
            for a, t in normal:           # sources in increasing order
                if t == b:
                    total += sent[a]
            x = (total - p.lower) * p.gain
            new.append(0.0 if x < 0.0 else 1.0 if x > 1.0 else x)
        out = new
    outputs = [0.0 if vetoed(out, b) else out[b] for b in net.output_units]
    return out, outputs
