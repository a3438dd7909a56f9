"""Exploration by failure rate P_f (§5.7, Fig. 5.4) and its GLIE decay."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.strategy.exploration import (
    action_probabilities,
    choose_action,
    decayed_epsilon,
    greedy_probability,
)


def test_p_f_runs_from_one_minus_epsilon_to_epsilon():
    eps = 0.1
    assert greedy_probability(0.0, eps) == pytest.approx(0.9)  # f = 0: random with epsilon
    assert greedy_probability(1.0, eps) == pytest.approx(0.1)  # f = 1: greedy only by chance
    assert greedy_probability(0.5, eps) == pytest.approx(0.5)
    fs = np.linspace(0, 1, 11)
    p = np.array([greedy_probability(f, eps) for f in fs])
    assert np.allclose(np.diff(p), np.diff(p)[0]) and np.all(np.diff(p) < 0)  # linear, falling
    assert greedy_probability(0.0, 0.0) == 1.0  # epsilon 0: purely greedy


def test_distribution_puts_the_rest_on_the_other_actions():
    p = action_probabilities(2, 0.25, 0.1, 4)
    assert p.sum() == pytest.approx(1.0)
    assert p[2] == pytest.approx(greedy_probability(0.25, 0.1))
    assert np.allclose(np.delete(p, 2), (1 - p[2]) / 3)
    assert action_probabilities(0, 0.9, 0.1, 1).tolist() == [1.0]


def test_choose_action_samples_that_distribution():
    rng = np.random.default_rng(0)
    n = 40_000
    counts = np.zeros(4)
    explored = 0
    for _ in range(n):
        a, e = choose_action(1, 0.3, 0.1, 4, rng)
        counts[a] += 1
        explored += e
    want = action_probabilities(1, 0.3, 0.1, 4)
    assert np.allclose(counts / n, want, atol=0.01)
    assert explored == n - counts[1]


def test_epsilon_decays_to_zero_but_is_not_summable():
    eps = [decayed_epsilon(0.1, n, 100.0) for n in range(0, 100_001, 1000)]
    assert eps[0] == pytest.approx(0.1) and eps[-1] < 1e-3 and np.all(np.diff(eps) < 0)
    assert decayed_epsilon(0.1, 100, 100.0) == pytest.approx(0.05)
    # GLIE: sum_n epsilon(n) diverges (harmonic), so every action is still tried infinitely often
    partial = np.cumsum([decayed_epsilon(0.1, n, 100.0) for n in range(200_000)])
    assert partial[-1] - partial[99_999] > 0.5
    assert decayed_epsilon(0.1, 10**9, None) == 0.1
