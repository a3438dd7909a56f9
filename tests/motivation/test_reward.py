from __future__ import annotations

import numpy as np
import pytest

from swarm.motivation.reward import THRESHOLD_REWARD, split_reward


def test_slow_change_is_a_reward_rate_positive_when_mu_falls():
    r, rho = split_reward([2.0], [1.95], 0.1, threshold_reward=1.0)  # mu_dot = -0.5/s
    assert r.tolist() == [0.0]
    assert rho.tolist() == pytest.approx([0.5])


def test_slow_rise_is_a_negative_reward_rate():
    r, rho = split_reward([2.0], [2.01], 0.1, threshold_reward=1.0)  # mu_dot = +0.1/s
    assert r.tolist() == [0.0]
    assert rho.tolist() == pytest.approx([-0.1])


def test_fast_fall_is_a_transition_reward_of_the_fall_itself():
    r, rho = split_reward([30.0], [10.0], 0.1, threshold_reward=1.0)  # mu_dot = -200/s
    assert r.tolist() == [20.0]  # -Delta mu, not -mu_dot = 200
    assert rho.tolist() == [0.0]


def test_fast_rise_is_a_negative_transition_reward():
    r, rho = split_reward([1.0], [3.0], 0.5, threshold_reward=1.0)  # mu_dot = +4/s
    assert r.tolist() == [-2.0] and rho.tolist() == [0.0]


def test_exactly_at_theta_r_is_a_reward_rate_just_above_a_transition():
    r, rho = split_reward([2.0], [1.5], 0.5, threshold_reward=1.0)  # |mu_dot| = 1.0 exactly
    assert (r.tolist(), rho.tolist()) == ([0.0], [1.0])
    r, rho = split_reward([2.0], [1.49], 0.5, threshold_reward=1.0)
    assert r.tolist() == pytest.approx([0.51]) and rho.tolist() == [0.0]


def test_transition_reward_does_not_depend_on_the_control_period():
    for dt in (0.01, 0.1, 1.0):
        assert split_reward([100.0], [90.0], dt, THRESHOLD_REWARD)[0].tolist() == [10.0]


def test_excitation_stays_in_rho_on_a_jump():
    # mu rose by 0.1/s * 0.1 s and fell by 10 in the same step
    r, rho = split_reward([100.0], [100.0 + 0.01 - 10.0], 0.1, 1.0, excitation=0.1)
    assert r.tolist() == pytest.approx([10.0]) and rho.tolist() == [-0.1]
    assert r[0] + rho[0] * 0.1 == pytest.approx(10.0 - 0.01)  # the step's reward is -Delta mu


def test_no_elapsed_time_makes_any_change_a_jump():
    r, rho = split_reward([5.0, 1.0], [3.0, 1.0], 0.0, 1.0)
    assert r.tolist() == [2.0, 0.0] and rho.tolist() == [0.0, 0.0]


def test_split_is_per_drive():
    r, rho = split_reward(np.array([5.0, 5.0, 5.0]), np.array([4.99, 0.0, 5.2]), 0.1, 1.0)
    assert r.tolist() == pytest.approx([0.0, 5.0, -0.2])
    assert rho.tolist() == pytest.approx([0.1, 0.0, 0.0])


@pytest.mark.parametrize("dt, theta", [(-0.1, 1.0), (float("nan"), 1.0), (0.1, 0.0), (0.1, -1.0)])
def test_bad_arguments_are_errors(dt, theta):
    with pytest.raises(ValueError):
        split_reward([1.0], [1.0], dt, theta)
