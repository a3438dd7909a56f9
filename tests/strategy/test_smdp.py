"""SMDP statistics: Eq. 5.17-5.20 on hand-computed cases, P(s'|s,a), removal and rebuild."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.strategy.smdp import SmdpModel, gamma_running_average

BETA = 0.1


def _hand_model(estimate: str = "factored") -> SmdpModel:
    """s=0, a=1: twice to s'=2 (d = 1 s and 3 s), once to s'=5 (d = 2 s)."""
    m = SmdpModel(BETA, estimate)
    m.add(0, 1, 2, 1.0, 10.0, 0.0, False)
    m.add(0, 1, 2, 3.0, 0.0, -1.0, True)
    m.add(0, 1, 5, 2.0, 0.0, 0.5, False)
    return m


def test_counts_and_transition_probabilities():
    m = _hand_model()
    assert (m.n(0, 1, 2), m.n(0, 1, 5), m.n_sa(0, 1), m.n_s(0)) == (2, 1, 3, 3)
    assert m.p(2, 0, 1) == pytest.approx(2 / 3) and m.p(5, 0, 1) == pytest.approx(1 / 3)
    assert m.p(7, 0, 1) == 0.0 and m.n_sa(0, 0) == 0
    assert m.successors(0, 1) == [2, 5] and m.predecessors(2) == [(0, 1)]
    assert m.failure_rate(0, 1) == pytest.approx(1 / 3)


def test_gamma_hat_is_the_running_average_of_eq_5_19():
    m = _hand_model()
    assert m.gamma_hat(0, 1, 2) == pytest.approx((math.exp(-0.1) + math.exp(-0.3)) / 2)
    rng = np.random.default_rng(0)
    durations = rng.uniform(0, 10, 50)
    g, m2 = 0.0, SmdpModel(BETA)
    for n, d in enumerate(durations, 1):
        g = gamma_running_average(g, n, d, BETA)  # Eq. 5.19, step by step
        m2.add(3, 0, 4, d, 0.0, 0.0, False)
    assert m2.gamma_hat(3, 0, 4) == pytest.approx(g, rel=1e-12)


def test_lambda_eq_5_18():
    m = _hand_model()
    assert m.lam(0, 1, 5) == pytest.approx((1 - math.exp(-0.2)) / 0.1)


def test_reward_hat_eq_5_20_by_hand():
    m = _hand_model()
    g2 = (math.exp(-0.1) + math.exp(-0.3)) / 2
    g5 = math.exp(-0.2)
    # sigma_r(0,1,2) = 10, sigma_rho(0,1,2) = -1; sigma_r(0,1,5) = 0, sigma_rho(0,1,5) = 0.5
    want = (g2 * (10 - (-1) / BETA) + (-1) / BETA + g5 * (0 - 0.5 / BETA) + 0.5 / BETA) / 3
    assert m.reward_hat(0, 1) == pytest.approx(want, rel=1e-12)
    assert m.sigma(0, 1, 2) == (10.0, -1.0)


def test_reward_hat_by_default_is_the_mean_of_each_transitions_discounted_reward():
    m = _hand_model("sample")
    own = [math.exp(-0.1) * 10.0, (1 - math.exp(-0.3)) * -1.0 / BETA,
           (1 - math.exp(-0.2)) * 0.5 / BETA]
    assert m.reward_hat(0, 1) == pytest.approx(sum(own) / 3, rel=1e-12)
    assert m.q_transition(0, 1, 2, {2: 4.0}) == pytest.approx(
        (own[0] + own[1]) / 2 + m.gamma_hat(0, 1, 2) * 4.0, rel=1e-12)


def test_the_factored_eq_5_20_overpays_a_slow_reward_that_shares_its_successor_with_fast_failures():
    """The mechanism of issue 17 in two transitions: a 30-s carry paying 10,000 and a 2-s
    failure, both back into the one region. Eq. 5.14's expected discounted reward is the mean
    of e^{-beta d} r; Eq. 5.20 multiplies the mean discount by the mean reward."""
    sample, factored = SmdpModel(BETA, "sample"), SmdpModel(BETA, "factored")
    for m in (sample, factored):
        m.add(0, 0, 0, 30.0, 10_000.0, 0.0, False)
        m.add(0, 0, 0, 2.0, 0.0, 0.0, True)
    truth = 10_000.0 * math.exp(-3.0) / 2
    assert sample.reward_hat(0, 0) == pytest.approx(truth, rel=1e-12)
    assert factored.reward_hat(0, 0) == pytest.approx(
        (math.exp(-3.0) + math.exp(-0.2)) / 2 * 10_000.0 / 2, rel=1e-12)
    assert factored.reward_hat(0, 0) > 8 * truth
    with pytest.raises(ValueError, match="reward_estimate"):
        SmdpModel(BETA, "mean")


@pytest.mark.parametrize("estimate", ["sample", "factored"])
def test_remove_and_rebuild_keep_the_discounted_rewards(estimate):
    rng = np.random.default_rng(3)
    rows = [(int(rng.integers(3)), int(rng.integers(2)), int(rng.integers(3)),
             float(rng.exponential(5.0)), float(rng.normal()), float(rng.normal()), False)
            for _ in range(60)]
    one, many = SmdpModel(BETA, estimate), SmdpModel(BETA, estimate)
    for row in rows:
        one.add(*row)
    one.add(0, 0, 1, 7.0, 3.0, 1.0, False)
    one.remove(0, 0, 1, 7.0, 3.0, 1.0, False)
    cols = [np.array(c) for c in zip(*rows)]
    many.add_many(*cols)
    for s in range(3):
        for a in one.actions(s):
            assert one.reward_hat(s, a) == pytest.approx(many.reward_hat(s, a), rel=1e-9)


def test_eq_5_17_and_eq_5_20_agree():
    rng = np.random.default_rng(1)
    m = SmdpModel(0.3, "factored")
    for _ in range(400):
        m.add(int(rng.integers(4)), int(rng.integers(3)), int(rng.integers(5)),
              float(rng.exponential(2.0)), float(rng.normal()), float(rng.normal()), False)
    for s in range(4):
        for a in m.actions(s):
            assert m.reward_hat(s, a) == pytest.approx(m.reward_expected(s, a), rel=1e-10)


def test_q_of_eq_5_15_is_the_p_weighted_sum_of_eq_5_23():
    m = _hand_model()
    values = {2: 4.0, 5: -3.0}
    q = m.q_value(0, 1, values)
    want = m.reward_hat(0, 1) + sum(m.p(s2, 0, 1) * m.gamma_hat(0, 1, s2) * values[s2] for s2 in (2, 5))
    assert q == pytest.approx(want, rel=1e-12)
    assert q == pytest.approx(sum(m.p(s2, 0, 1) * m.q_transition(0, 1, s2, values) for s2 in (2, 5)))


def test_remove_undoes_add_exactly():
    m = _hand_model()
    m.remove(0, 1, 2, 3.0, 0.0, -1.0, True)
    assert m.n(0, 1, 2) == 1 and m.failure_rate(0, 1) == 0.0
    assert m.gamma_hat(0, 1, 2) == pytest.approx(math.exp(-0.1))
    m.remove(0, 1, 2, 1.0, 10.0, 0.0, False)
    m.remove(0, 1, 5, 2.0, 0.0, 0.5, False)
    assert m.actions(0) == [] and m.predecessors(2) == [] and m.n_transitions == 0
    assert m.regions() == set()


def test_drop_regions_and_add_many_rebuild_the_same_model():
    rng = np.random.default_rng(2)
    rows = [(int(rng.integers(5)), int(rng.integers(3)), int(rng.integers(5)), float(rng.uniform(0, 4)),
             float(rng.normal()), float(rng.normal()), bool(rng.random() < 0.2)) for _ in range(300)]
    full = SmdpModel(BETA)
    for r in rows:
        full.add(*r)
    part = SmdpModel(BETA)
    part.add_many(*map(np.array, zip(*rows)))
    touched = part.drop_regions({1, 3})
    assert touched <= {0, 2, 4} and touched
    assert not any(1 in (s, s2) or 3 in (s, s2) for s in part.regions() for a in part.actions(s)
                   for s2 in part.successors(s, a))
    part.add_many(*map(np.array, zip(*[r for r in rows if 1 in (r[0], r[2]) or 3 in (r[0], r[2])])))
    values = {s: float(s) for s in range(5)}
    for s in range(5):
        assert part.actions(s) == full.actions(s)
        for a in full.actions(s):
            assert part.successors(s, a) == full.successors(s, a)
            assert part.n_sa(s, a) == full.n_sa(s, a)
            assert part.failure_rate(s, a) == pytest.approx(full.failure_rate(s, a))
            assert part.q_value(s, a, values) == pytest.approx(full.q_value(s, a, values), rel=1e-10)
    assert part.n_transitions == full.n_transitions == 300
