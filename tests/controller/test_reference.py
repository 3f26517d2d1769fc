"""The scalar reference network step (controller.reference) against the batched kernels
with noise on: given the same ε, one unit at a time gives the same outputs bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from controller import NetworkBatch, NetworkParams, decode_network, random_network_bits
from controller.reference import reference_step


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_reference_with_the_batchs_noise_gives_its_outputs_bit_for_bit(backend):
    rng = np.random.default_rng(21)
    nets = [decode_network(random_network_bits(rng, int(rng.integers(5, 50))), 2) for _ in range(12)]
    p = NetworkParams()
    batch = NetworkBatch(nets, p, backend, prune=False)   # every unit draws noise, as in the reference
    batch.reset(np.arange(12) + 3)
    table = batch._table
    states = [[0.0] * net.n_units for net in nets]
    for t in range(4):
        touch = (rng.random((12, 6)) < 0.3).astype(float)
        eyes = rng.random((12, 2))
        iters, codes = batch.draw()
        motors, outputs = batch.advance(np.concatenate([touch, eyes], axis=1), iters, codes)
        base = 0
        for r, net in enumerate(nets):
            m, k = net.n_units, int(iters[r])
            eps = table[codes[base: base + k * m]].reshape(k, m).tolist()
            base += k * m
            states[r], ref = reference_step(net, states[r], touch[r], eyes[r], k, p, noise=eps)
            assert outputs[r].tolist() == ref, f"robot {r}, step {t}"
    assert np.std(outputs) > 0


def test_noise_changes_what_the_reference_computes():
    net = decode_network(random_network_bits(np.random.default_rng(2), 40), 2)
    p = NetworkParams()
    quiet = reference_step(net, [0.0] * net.n_units, [0.0] * 6, [0.5, 0.5], 100, p)[0]
    noisy = reference_step(net, [0.0] * net.n_units, [0.0] * 6, [0.5, 0.5], 100, p,
                           noise=[[0.1] * net.n_units] * 100)[0]
    assert quiet != noisy
