import numpy as np
import pytest

from evolution.saga import (linear_rank_weights, matching_cut, mutate, one_point_crossover, per_bit_rate, rank_select,
                            saga_crossover)


def bits(rng, n):
    return rng.integers(0, 2, n).astype(np.uint8)


@pytest.mark.parametrize("n", [5, 40, 41])
def test_linear_ranking_gives_the_best_twice_the_medians_expected_offspring(n):
    w = linear_rank_weights(n, 2.0) * n
    median = np.interp((n - 1) / 2, np.arange(n), w)
    assert w[-1] == pytest.approx(2 * median)
    assert w.sum() == pytest.approx(n)
    assert w[0] == pytest.approx(0.0)


def test_rank_select_draws_the_best_about_twice_as_often_as_the_median():
    rng = np.random.default_rng(0)
    fitness = np.arange(41, dtype=float)[::-1]  # individual 0 is best, 20 the median
    picks = rank_select(fitness, 200_000, rng)
    counts = np.bincount(picks, minlength=41)
    assert counts[0] / counts[20] == pytest.approx(2.0, rel=0.05)


def test_saga_crossover_of_two_identical_parents_returns_that_parent():
    rng = np.random.default_rng(1)
    for n in (0, 1, 7, 120, 480):
        a = bits(rng, n)
        for _ in range(5):
            assert np.array_equal(saga_crossover(a, a.copy(), rng), a)


def test_saga_matching_cut_finds_the_homologous_point_after_an_insertion():
    rng = np.random.default_rng(2)
    a = bits(rng, 300)
    b = np.concatenate([a[:100], bits(rng, 12), a[100:]])
    j, score = matching_cut(a, 200, b)
    assert j == 212
    assert score == 300


def test_children_lengths_stay_close_to_their_parents():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = bits(rng, 240)
        b = a.copy()
        # the other parent: a relative with a few point mutations and one indel
        b = mutate(b, 0.02, rng)
        k = int(rng.integers(0, 240))
        b = np.concatenate([b[:k], bits(rng, int(rng.integers(0, 13))), b[k:]])
        c = saga_crossover(a, b, rng)
        assert min(len(a), len(b)) - 13 <= len(c) <= max(len(a), len(b)) + 13


def test_mutation_rate_matches_its_setting_over_many_draws():
    rng = np.random.default_rng(4)
    n, rate = 200, per_bit_rate(1.0, 200)
    flips = [int((mutate(np.zeros(n, np.uint8), rate, rng) == 1).sum()) for _ in range(20_000)]
    assert np.mean(flips) == pytest.approx(1.0, rel=0.03)


def test_one_point_crossover_keeps_length_and_takes_a_prefix_and_suffix():
    rng = np.random.default_rng(5)
    a, b = np.zeros(8, np.uint8), np.ones(8, np.uint8)
    for _ in range(50):
        c = one_point_crossover(a, b, rng)
        assert len(c) == 8
        assert np.all(np.diff(c.astype(int)) >= 0)  # 0...0 1...1


def test_a_held_count_changes_only_the_count_bits_and_takes_the_same_random_draws():
    from evolution.breeding import make_child
    from evolution.genotype import COUNT_FIELD, random_genotype

    rng = np.random.default_rng(3)
    a, b = (random_genotype(rng, genetic_receptors=True, receptor_elevation=True) for _ in range(2))
    b = b.__class__(b.network, b.optics[:COUNT_FIELD.start] + a.optics[COUNT_FIELD] + b.optics[COUNT_FIELD.stop:])
    rest = lambda g: g.optics[:COUNT_FIELD.start] + g.optics[COUNT_FIELD.stop:]  # noqa: E731
    changed = 0
    for seed in range(200):
        r_free, r_held = np.random.default_rng(seed), np.random.default_rng(seed)
        free = make_child(a, b, r_free, crossover=1.0, mutation=20.0)
        held = make_child(a, b, r_held, crossover=1.0, mutation=20.0, hold_count=True)
        assert r_held.bit_generator.state == r_free.bit_generator.state     # the same draws
        assert (held.network, rest(held)) == (free.network, rest(free))     # the same child elsewhere
        assert held.optics[COUNT_FIELD] == a.optics[COUNT_FIELD]            # the parents' shared count
        changed += held.optics[COUNT_FIELD] != free.optics[COUNT_FIELD]
    assert changed > 0                                                      # without the hold, mutation reaches it


def test_held_optics_keep_the_parents_shared_eyes_exactly_and_take_the_same_random_draws():
    from evolution.breeding import make_child
    from evolution.genotype import random_genotype

    rng = np.random.default_rng(4)
    a, b = (random_genotype(rng, genetic_receptors=True, receptor_elevation=True) for _ in range(2))
    b = b.__class__(b.network, a.optics)                                    # one set of eyes, two networks
    changed = 0
    for seed in range(200):
        r_free, r_held = np.random.default_rng(seed), np.random.default_rng(seed)
        free = make_child(a, b, r_free, crossover=1.0, mutation=20.0)
        held = make_child(a, b, r_held, crossover=1.0, mutation=20.0, hold_optics=True)
        assert r_held.bit_generator.state == r_free.bit_generator.state     # the same draws
        assert held.network == free.network                                 # the same network
        assert held.optics == a.optics                                      # the eyes, every bit
        changed += free.optics != a.optics
    assert changed > 0                                                      # without the hold, mutation reaches them
