"""Approximated motivation and the reconstruction of interactions (§8.5, Eq. 8.29, 8.30)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.imitation.integrate import approximate_motivation, episode, tick_rewards
from swarm.imitation.recognize import Step


def test_eq_8_29_rescales_the_demonstrators_drive_to_the_imitators_range():
    leds = np.array([-10.0, -20.0])
    got = approximate_motivation(leds, own_span=5.0, demonstrator_span=10.0)
    np.testing.assert_allclose(got, [5.0, 10.0])
    np.testing.assert_allclose(approximate_motivation(leds, 5.0, 0.0), [0.0, 0.0])


def test_rewards_follow_eq_5_11_and_are_summed_per_interaction():
    times = 0.1 * np.arange(6)
    mu = np.array([100.0, 100.01, 100.02, 80.02, 80.03, 80.04])  # drift 0.1/s, a fall of 20
    r, rho = tick_rewards(mu, times, threshold_reward=1.0)
    np.testing.assert_allclose(r, [0, 0, 0, 20.0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(rho, [0, -0.1, -0.1, 0, -0.1, -0.1], atol=1e-6)
    obs = np.arange(12, dtype=float).reshape(6, 2)
    ep = episode("d", [Step(0, 2, 0, 1, 0), Step(2, 5, 0, 0, 1)], obs, times, r, rho)
    np.testing.assert_allclose(ep.observations, obs[[0, 2, 5]])
    assert ep.actions == (1, 0)
    assert ep.durations == pytest.approx((0.2, 0.3))
    (r1, rho1), (r2, rho2) = ep.reward_splits
    assert (r1, rho1) == pytest.approx((0.0, -0.1), abs=1e-6)
    assert (r2, rho2) == pytest.approx((20.0, -0.2 / 3 * 1.0), abs=1e-6)
    assert ep.total_reward == pytest.approx(0.02 + 20.0 + 0.02, abs=1e-6)
    assert ep.transition_reward == pytest.approx(20.0)
