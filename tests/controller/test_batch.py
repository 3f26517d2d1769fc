"""Batched stepping: agrees exactly with a one-network scalar reference (noise off),
the numba and numpy backends agree bit for bit (noise on), state carries over."""

from __future__ import annotations

import numpy as np
import pytest

from controller import Network, NetworkBatch, NetworkParams, decode_network, random_network_bits
from controller.reference import reference_step

QUIET = NetworkParams(noise=0.0)          # iteration counts still vary per robot and step
NOISY = NetworkParams()


def mixed_networks(rng) -> list[Network]:
    nets = [decode_network("", 0), Network.build(2, normal=[(10, 10)]),
            Network.build(1, normal=[(6, 7), (7, 9)], veto=[(0, 7)])]
    for i in range(21):
        k = int(rng.choice([0, 2, 3]))
        nets.append(decode_network(random_network_bits(rng, int(rng.integers(1, 80))), k))
    # dense hand-made nets with many links, vetoes and loops
    for _ in range(6):
        units = 12 + int(rng.integers(0, 5))
        pairs = rng.integers(0, units, size=(40, 2))
        is_veto = rng.random(40) < 0.25
        nets.append(Network.build(2, pairs[~is_veto].tolist(), pairs[is_veto].tolist(), hidden=units - 12))
    return nets


def sensor_sequence(rng, n, k, steps):
    touch = (rng.random((steps, n, 6)) < 0.3) * rng.random((steps, n, 6))
    eyes = rng.random((steps, n, k))
    return touch, eyes


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_batched_step_agrees_exactly_with_the_scalar_reference(backend):
    rng = np.random.default_rng(11)
    nets = mixed_networks(rng)
    n = len(nets)
    batch = NetworkBatch(nets, QUIET, backend)
    batch.reset(np.random.default_rng(12))
    states = [[0.0] * net.n_units for net in nets]
    touch, eyes = sensor_sequence(rng, n, 3, 6)
    for t in range(6):
        iters, codes = batch.draw()
        motors, outputs = batch.advance(np.concatenate([touch[t], eyes[t]], axis=1), iters, codes)
        for r, net in enumerate(nets):
            states[r], ref = reference_step(net, states[r], touch[t, r], eyes[t, r], int(iters[r]), QUIET)
            assert outputs[r].tolist() == ref, f"robot {r}, step {t}"
            assert motors[r].tolist() == [ref[0] - ref[1], ref[2] - ref[3]]
        kept = batch.state()
        for r, net in enumerate(nets):
            assert kept[r].tolist() == [states[r][u] for u in np.flatnonzero(net.live_units())]
    assert len({tuple(o) for o in outputs.tolist()}) > 3  # the networks do differ


def test_pruning_dead_units_does_not_change_the_outputs():
    rng = np.random.default_rng(13)
    nets = [decode_network(random_network_bits(rng, 60), 2) for _ in range(30)]
    a, b = NetworkBatch(nets, QUIET, prune=True), NetworkBatch(nets, QUIET, prune=False)
    a.reset(np.random.default_rng(1))
    b.reset(np.random.default_rng(1))
    assert a.n_units.sum() < b.n_units.sum()
    touch, eyes = sensor_sequence(rng, 30, 2, 5)
    for t in range(5):
        assert np.array_equal(a.step(touch[t], eyes[t])[1], b.step(touch[t], eyes[t])[1])


def test_numba_and_numpy_agree_bit_for_bit_with_noise_on():
    rng = np.random.default_rng(14)
    nets = mixed_networks(rng)
    fast, slow = NetworkBatch(nets, NOISY, "numba"), NetworkBatch(nets, NOISY, "numpy")
    fast.reset(np.random.default_rng(15))
    slow.reset(np.random.default_rng(15))
    touch, eyes = sensor_sequence(rng, len(nets), 3, 8)
    for t in range(8):
        mf, of = fast.step(touch[t], eyes[t])
        ms, os_ = slow.step(touch[t], eyes[t])
        assert np.array_equal(of, os_) and np.array_equal(mf, ms)
    assert all(np.array_equal(x, y) for x, y in zip(fast.state(), slow.state()))
    assert 0 < of.mean() < 1


def test_a_network_steps_the_same_alone_or_inside_a_batch():
    nets = mixed_networks(np.random.default_rng(18))
    touch, eyes = sensor_sequence(np.random.default_rng(19), len(nets), 3, 4)
    seeds = np.arange(100, 100 + len(nets))
    big = NetworkBatch(nets, NOISY)
    big.reset(seeds)
    one = NetworkBatch(nets[3:4], NOISY)
    one.reset(seeds[3:4])
    for t in range(4):
        assert np.array_equal(big.step(touch[t], eyes[t])[1][3], one.step(touch[t, 3:4], eyes[t, 3:4])[1][0])


def test_the_same_seed_gives_the_same_steps_and_another_seed_differs():
    nets = mixed_networks(np.random.default_rng(16))
    touch, eyes = sensor_sequence(np.random.default_rng(17), len(nets), 3, 3)

    def run(seed):
        b = NetworkBatch(nets, NOISY)
        b.reset(np.random.default_rng(seed))
        return np.array([b.step(touch[t], eyes[t])[1] for t in range(3)])

    assert np.array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_each_robot_runs_its_own_number_of_iterations(backend):
    # front bumper → H0 → S1: the bumper's signal needs three iterations to reach S1's output
    net = Network.build(0, normal=[(0, 10), (10, 6)], hidden=1)
    batch = NetworkBatch([net] * 4, QUIET, backend)
    sensors = np.zeros((4, 6))
    sensors[:, 0] = 1.0
    _, outputs = batch.advance(sensors, np.array([1, 2, 3, 0]), np.zeros(1, np.uint8))
    assert outputs[:, 0].tolist() == [0.0, 0.0, 1.0, 0.0]


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_state_carries_over_between_steps_until_reset(backend):
    # bumper → S1, S1 → S1: a touch switches the left motor on and the loop keeps it on
    net = Network.build(0, normal=[(0, 6), (6, 6)])
    batch = NetworkBatch([net], QUIET, backend)
    batch.reset(np.random.default_rng(0))
    bump, free = np.array([[1.0, 0, 0, 0, 0, 0]]), np.zeros((1, 6))
    assert batch.step(free)[0][0, 0] == 0.0
    assert batch.step(bump)[0][0, 0] == 1.0
    assert all(batch.step(free)[0][0, 0] == 1.0 for _ in range(5))
    batch.reset()
    assert batch.step(free)[0][0, 0] == 0.0


def test_each_network_reads_only_its_own_eyes_from_padded_columns():
    see = Network.build(1, normal=[(6, 7)])      # eye0 → S1
    blind = Network.build(0, normal=[(0, 6)])    # front bumper → S1
    batch = NetworkBatch([see, blind], QUIET)
    batch.reset(np.random.default_rng(0))
    motors, _ = batch.step(np.zeros((2, 6)), np.array([[1.0, 1.0], [1.0, 1.0]]))
    assert motors[:, 0].tolist() == [1.0, 0.0]


def test_bad_inputs_are_refused_with_clear_errors():
    nets = [Network.build(2), Network.build(0)]
    with pytest.raises(ValueError, match="backend"):
        NetworkBatch(nets, backend="cuda")
    batch = NetworkBatch(nets, NOISY)
    with pytest.raises(ValueError, match="seeds"):
        batch.step(np.zeros((2, 6)), np.zeros((2, 2)))
    batch.reset(0)
    with pytest.raises(ValueError, match="touch"):
        batch.step(np.zeros((3, 6)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="eyes"):
        batch.step(np.zeros((2, 6)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="noise codes"):
        batch.advance(np.zeros((2, 8)), np.array([100, 100]), np.zeros(10, np.uint8))


def test_non_finite_sensor_values_never_reach_the_outputs():
    net = Network.build(2, normal=[(6, 8), (0, 8)])
    batch = NetworkBatch([net] * 2, QUIET)
    batch.reset(np.random.default_rng(0))
    touch = np.array([[np.nan, 0, 0, 0, 0, 0], [np.inf, 0, 0, 0, 0, 0]])
    motors, outputs = batch.step(touch, np.array([[np.nan, 0.0], [-np.inf, 0.0]]))
    assert np.all(np.isfinite(outputs)) and outputs.min() >= 0 and outputs.max() <= 1
