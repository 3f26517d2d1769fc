"""The unit model: parameters, noise, veto semantics, idle units and Figure 9's jammed self-loop."""

from __future__ import annotations

import numpy as np
import pytest

from controller import Network, NetworkBatch, NetworkParams, noise_table, transfer
from controller.units import draw_iterations, fill_stream_codes, stream_codes
from rig.interface import robot_keys
from rig.interface import quantise_motors

P = NetworkParams()
QUIET = NetworkParams(noise=0.0, iteration_sd=0.0)
# unit indices of a one-eyed network: touch 0..5, eye 6, outputs S1..S4 = 7..10, hidden from 11
FRONT_BUMPER, EYE, S1, S2, S3, S4, H0 = 0, 6, 7, 8, 9, 10, 11


def run(net: Network, steps: int, touch=None, eyes=None, robots: int = 1, params=QUIET, seed: int = 0):
    batch = NetworkBatch([net] * robots, params)
    batch.reset(np.random.default_rng(seed))
    touch = np.zeros((robots, 6)) if touch is None else np.broadcast_to(np.asarray(touch, float), (robots, 6))
    eyes = np.zeros((robots, net.n_eyes)) if eyes is None else np.broadcast_to(np.asarray(eyes, float), (robots, net.n_eyes))
    out = [batch.step(touch, eyes) for _ in range(steps)]
    return batch, np.array([m for m, _ in out]), np.array([o for _, o in out])


def test_default_parameters_bound_idle_output_below_the_motor_stop_band_and_keep_jams_on():
    assert P.gain == pytest.approx(2.0)
    assert P.idle_bound == pytest.approx(0.2)
    assert P.idle_bound < 0.25                 # an unconnected output never moves a wheel
    assert P.jam_margin > 0                    # a saturated self-loop survives the worst noise
    assert P.veto > P.lower + 0.5 * (P.upper - P.lower)


@pytest.mark.parametrize("bad", [dict(lower=0.6), dict(veto=0.01), dict(noise=-0.1), dict(noise_clip=0.0),
                                 dict(min_iterations=101), dict(max_iterations=99), dict(iterations=0),
                                 dict(upper=float("nan"))])
def test_params_reject_inconsistent_values(bad):
    with pytest.raises(ValueError):
        NetworkParams(**bad)


def test_transfer_is_linear_between_the_thresholds_and_clipped_outside():
    x = np.array([-1.0, 0.0, 0.05, 0.3, 0.55, 2.0])
    assert np.allclose(transfer(x, P), [0.0, 0.0, 0.0, 0.5, 1.0, 1.0])


def test_noise_table_is_a_symmetric_gaussian_truncated_at_three_sd():
    t = noise_table(P)
    assert t.shape == (256,)
    assert np.array_equal(t, -t[::-1])
    assert np.abs(t).max() <= 3 * P.noise
    assert np.abs(t).max() > 2.7 * P.noise
    assert t.std() == pytest.approx(0.986 * P.noise, rel=0.01)   # s.d. of N(0,1) truncated at ±3
    assert np.all(np.diff(t) > 0)


def test_iteration_counts_vary_around_100_within_their_range():
    n = draw_iterations(robot_keys(1, 10000), 0, P)
    assert n.min() >= 80 and n.max() <= 120
    assert abs(n.mean() - 100) < 0.5
    assert 9 < n.std() < 11
    assert np.all(draw_iterations(robot_keys(1, 5), 0, NetworkParams(iteration_sd=0.0)) == 100)


def test_noise_codes_are_uniform_bytes_seeded_and_the_same_from_both_generators():
    keys = robot_keys(3, 4)
    counts = np.array([25000, 0, 50001, 25000])
    a = stream_codes(keys, 7, counts)
    assert a.dtype == np.uint8 and a.size == 100001
    assert np.array_equal(a, stream_codes(keys, 7, counts))
    assert abs(a.mean() - 127.5) < 1.5
    assert np.bincount(a, minlength=256).min() > 250
    b = np.empty_like(a)
    fill_stream_codes(keys, np.uint64(7), counts, b)
    assert np.array_equal(a, b)


def test_a_robots_noise_codes_do_not_depend_on_the_rest_of_its_batch():
    keys = robot_keys([5, 6, 7], 3)
    counts = np.array([300, 1400, 90])
    together = stream_codes(keys, 2, counts)
    alone = stream_codes(keys[1:2], 2, counts[1:2])
    assert np.array_equal(together[300:1700], alone)


def test_a_veto_above_threshold_silences_the_targets_outputs_and_its_motor_signal():
    # eye → S1 → S3 (normal), front bumper ⇒ S1 (veto)
    net = Network.build(1, normal=[(EYE, S1), (S1, S3)], veto=[(FRONT_BUMPER, S1)])
    touch = np.zeros(6)
    touch[0] = 1.0                          # bumper unit output 1 > 0.75
    batch, motors, outputs = run(net, 3, touch=touch, eyes=[1.0])
    assert outputs[-1, 0, 0] == 0.0         # S1's motor signal is switched off
    assert outputs[-1, 0, 2] == 0.0            # and nothing reaches S3 along S1's normal link
    live = np.flatnonzero(net.live_units())
    s1_state = batch.state()[0][np.searchsorted(live, S1)]
    assert s1_state == 1.0                  # S1 itself is still on, only its outputs are cut


def test_a_veto_below_threshold_has_no_effect():
    net = Network.build(1, normal=[(EYE, S1), (S1, S3)], veto=[(FRONT_BUMPER, S1)])
    touch = np.zeros(6)
    touch[0] = 0.4                          # bumper unit output 0.7 < 0.75
    _, motors, outputs = run(net, 3, touch=touch, eyes=[1.0])
    assert outputs[-1, 0, 0] == 1.0 and outputs[-1, 0, 2] == 1.0
    assert np.array_equal(motors[-1, 0], [1.0, 1.0])


def test_a_vetoed_unit_keeps_its_own_veto_links():
    # bumper ⇒ H0 (veto) and H0 ⇒ S1 (veto); H0 is driven on by the eye. Vetoing H0's
    # normal outputs leaves its veto on S1 in force.
    net = Network.build(1, normal=[(EYE, H0), (EYE, S1)], veto=[(FRONT_BUMPER, H0), (H0, S1)], hidden=1)
    touch = np.zeros(6)
    touch[0] = 1.0
    _, _, outputs = run(net, 3, touch=touch, eyes=[1.0])
    assert outputs[-1, 0, 0] == 0.0


def test_a_unit_with_no_input_outputs_only_bounded_noise():
    net = Network.build(2)                  # no links at all
    _, motors, outputs = run(net, 20, robots=200, params=P, seed=4)
    assert outputs.max() <= P.idle_bound
    assert outputs.max() > 0.05             # the noise is there
    assert outputs.mean() < 0.03
    assert np.abs(motors).max() < 0.25      # never past the quantiser's stop band


def test_a_self_looped_output_unit_jams_its_motor_full_on_once_noise_starts_it():
    # Figure 9's right motor: S3 feeds back into itself and has no other input.
    # One iteration per step, to watch it start: off at first, on within a few hundred
    # iterations, then on for good.
    net = Network.build(2, normal=[(10, 10)])  # two eyes: S3 is unit 10
    one = NetworkParams(iterations=1, min_iterations=1, max_iterations=1, iteration_sd=0.0)
    _, _, outputs = run(net, 600, robots=100, params=one, seed=5)
    s3 = outputs[:, :, 2]
    assert np.all(s3[0] <= one.idle_bound)
    jammed_at = (s3 == 1.0).argmax(axis=0)
    assert np.all(s3.max(axis=0) == 1.0)
    assert all(np.all(s3[t:, r] == 1.0) for r, t in enumerate(jammed_at))


def test_with_default_parameters_the_self_loop_drives_the_right_wheel_full_on_within_steps():
    net = Network.build(2, normal=[(10, 10)])
    _, motors, outputs = run(net, 20, robots=100, params=P, seed=6)
    assert np.all(outputs[3:, :, 2] == 1.0)
    wheels = quantise_motors(motors[3:].reshape(-1, 2))
    assert np.all(wheels[:, 1] == 1.0) and np.all(wheels[:, 0] == 0.0)  # right full on, left stopped


def test_without_noise_a_self_loop_never_starts():
    net = Network.build(2, normal=[(10, 10)])
    _, motors, _ = run(net, 10, params=QUIET)
    assert np.all(motors == 0.0)


def test_outputs_are_in_0_1_and_motors_in_minus1_1_for_random_networks_and_inputs():
    rng = np.random.default_rng(6)
    nets = []
    for _ in range(50):
        units = 12 + int(rng.integers(0, 6))
        pairs = rng.integers(0, units, size=(int(rng.integers(0, 40)), 2))
        kinds = rng.random(len(pairs)) < 0.3
        nets.append(Network.build(2, pairs[~kinds].tolist(), pairs[kinds].tolist(), hidden=units - 12))
    batch = NetworkBatch(nets, P)
    batch.reset(rng)
    for _ in range(10):
        motors, outputs = batch.step(rng.random((50, 6)) * 2 - 0.5, rng.random((50, 2)) * 3 - 1)
        assert outputs.min() >= 0.0 and outputs.max() <= 1.0
        assert motors.min() >= -1.0 and motors.max() <= 1.0
    assert outputs.max() == 1.0 and motors.min() < 0
