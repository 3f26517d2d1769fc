"""The statistics of ``evolution.transfer``: paired intervals, where paths part, Shapley shares."""

import itertools

import numpy as np
import pytest

from evolution.transfer import (INGREDIENTS, Decomposition, Evaluation, config_name, configurations, paired,
                                parting_steps, t975, trial_specs)


def test_t_quantiles_match_the_table_and_approach_the_normal():
    assert t975(1) == 12.706 and t975(7) == 2.365 and t975(30) == 2.042
    assert abs(t975(60) - 2.000) < 2e-3 and abs(t975(120) - 1.980) < 2e-3 and abs(t975(10**6) - 1.96) < 1e-3


def test_a_paired_interval_is_mean_plus_minus_t_s_over_root_n():
    a = np.array([10.0, 12.0, 9.0, 11.0])
    b = a + np.array([-1.0, -2.0, -1.5, -0.5])
    p = paired(a, b)
    assert p.diff == pytest.approx(-1.25) and p.n == 4
    assert p.half_width == pytest.approx(3.182 * np.std([-1, -2, -1.5, -0.5], ddof=1) / 2)
    assert p.excludes_zero and p.ci[1] < 0
    assert not paired(a, a + np.array([1.0, -1.0, 0.5, -0.5])).excludes_zero
    with pytest.raises(ValueError):
        paired(a, b[:3])


def test_paths_part_at_the_first_step_beyond_the_distance():
    a = np.zeros((2, 6, 3))
    b = np.zeros((2, 6, 3))
    b[0, :, 0] = [0, 0.01, 0.03, 0.06, 0.02, 0.1]     # parts at step 3 (and the return does not undo it)
    b[1, :, 1] = 0.049                                  # never more than 0.05 apart
    assert parting_steps(a, b, 0.05).tolist() == [3, -1]


def test_the_trials_are_rig_runs_trials():
    s = trial_specs(4, 1)
    assert [x.trial for x in s] == [0, 1, 2, 3]
    assert [x.seed for x in s] == [int(v) for v in np.random.default_rng(1).integers(0, 2**63 - 1, size=4)]
    assert [x.seed for x in trial_specs(2, 1)] == [x.seed for x in s[:2]]    # fewer trials: the first ones


def _decomp(v) -> Decomposition:
    return Decomposition({c: Evaluation(config_name(c), np.asarray(v(c), float), np.zeros((3, 1, 3)), 0.0)
                          for c in configurations()})


def test_shapley_shares_add_up_to_the_gap_and_give_additive_effects_exactly():
    effect = {"motion": np.array([-10.0, -12.0, -8.0]), "eyes": np.array([-3.0, -1.0, -2.0]), "touch": np.zeros(3)}
    d = _decomp(lambda c: 100 + sum((effect[i] for i in c), np.zeros(3)))
    for i in INGREDIENTS:
        assert np.allclose(d.shapley(i), effect[i])
        assert np.allclose(d.into_sim(i).diff, effect[i].mean()) and np.allclose(d.out_of_gantry(i).diff, effect[i].mean())
    # with an interaction (eyes matter only with the gantry's motion) the shares still add up
    rng = np.random.default_rng(0)
    table = {c: rng.normal(100, 5, 3) for c in configurations()}
    d = _decomp(lambda c: table[c])
    assert np.allclose(sum(d.shapley(i) for i in INGREDIENTS), table[frozenset(INGREDIENTS)] - table[frozenset()])
    assert d.share("motion").n == 3


def test_configurations_cover_every_combination_once():
    cs = configurations()
    assert len(cs) == 8 == len(set(cs)) and cs[0] == frozenset() and cs[-1] == frozenset(INGREDIENTS)
    assert config_name(frozenset()) == "sim" and config_name(frozenset(INGREDIENTS)) == "gantry"
    assert config_name(frozenset({"touch", "eyes"})) == "sim+gantry-eyes+touch"
    assert {frozenset(c) for k in range(4) for c in itertools.combinations(INGREDIENTS, k)} == set(cs)
