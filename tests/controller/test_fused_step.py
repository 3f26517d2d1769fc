"""The numba path's fused step (noise hashed inline, iteration counts drawn ahead in
blocks) against the numpy path and the unfused kernel, across block boundaries."""

from __future__ import annotations

import numpy as np

from controller import NetworkBatch, NetworkParams, decode_network, random_network_bits
from controller.batch import ITERATION_BLOCK
from controller.units import draw_iterations, draw_iterations_calls
from rig.interface import robot_keys


def nets(seed: int, n: int = 17):
    rng = np.random.default_rng(seed)
    return [decode_network(random_network_bits(rng, int(rng.integers(1, 70))), int(rng.choice([0, 1, 2, 3])))
            for _ in range(n)]


def test_iteration_counts_drawn_in_blocks_equal_those_drawn_step_by_step():
    keys = robot_keys(9, 40)
    p = NetworkParams()
    block = draw_iterations_calls(keys, 2 * np.arange(5, 5 + 30, dtype=np.uint64), p)
    for i in range(30):
        assert np.array_equal(block[i], draw_iterations(keys, 2 * (5 + i), p))
    flat = draw_iterations_calls(keys, np.arange(3, dtype=np.uint64), NetworkParams(iteration_sd=0.0))
    assert np.all(flat == 100)


def test_the_fused_step_equals_the_numpy_path_over_more_than_a_block_of_steps():
    batch_nets = nets(1)
    n = len(batch_nets)
    fast, slow = NetworkBatch(batch_nets, backend="numba"), NetworkBatch(batch_nets, backend="numpy")
    fast.reset(np.arange(n) + 7)
    slow.reset(np.arange(n) + 7)
    rng = np.random.default_rng(2)
    for t in range(ITERATION_BLOCK + 6):
        touch = (rng.random((n, 6)) < 0.2).astype(float)
        eyes = rng.random((n, 4))                 # wider than any robot's eyes: each reads its own
        if t == 3:
            touch[0, 0], eyes[1, 0], eyes[2, 1] = np.nan, np.inf, -np.inf
        mf, of = fast.step(touch, eyes)
        ms, os_ = slow.step(touch, eyes)
        assert np.array_equal(of, os_) and np.array_equal(mf, ms), f"step {t}"
    assert all(np.array_equal(a, b) for a, b in zip(fast.state(), slow.state()))


def test_the_fused_step_equals_drawing_the_codes_and_advancing():
    batch_nets = nets(3)
    n = len(batch_nets)
    fused, plain = NetworkBatch(batch_nets), NetworkBatch(batch_nets)
    fused.reset(np.arange(n))
    plain.reset(np.arange(n))
    rng = np.random.default_rng(4)
    for t in range(5):
        touch, eyes = (rng.random((n, 6)) < 0.3).astype(float), rng.random((n, 3))
        iters, codes = plain.draw()
        want = plain.advance(np.concatenate([touch, eyes], axis=1), iters, codes)
        got = fused.step(touch, eyes)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
