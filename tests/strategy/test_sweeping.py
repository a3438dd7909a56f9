"""Values and greedy policy (Eq. 5.15, 5.16) by prioritized sweeping, against hand solutions and
full value iteration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.strategy.smdp import SmdpModel
from swarm.strategy.sweeping import PrioritizedSweeping, value_iteration

BETA = 0.1
G = math.exp(-BETA)  # discount of a 1 s transition


def _three_states() -> SmdpModel:
    """s0 -a0-> s1 -a0-> s2 (+10 on arrival), s2 a dead end; in s0, a1 stays (rate 0.5)."""
    m = SmdpModel(BETA)
    m.add(0, 0, 1, 1.0, 0.0, 0.0, False)
    m.add(1, 0, 2, 1.0, 10.0, 0.0, False)
    m.add(0, 1, 0, 1.0, 0.0, 0.5, False)
    return m


def test_three_state_smdp_solved_by_hand():
    m = _three_states()
    ps = PrioritizedSweeping(m, n_actions=2, initial_q=0.0, tolerance=1e-12)
    for s in (0, 1, 2):
        ps.add_region(s)
    while ps.pending:
        ps.sweep(10)
    v2 = 0.0  # no action known in s2: V = initial_q
    v1 = G * (10.0 + v2)  # Eq. 5.15: R-hat = gamma r, then + gamma V(s2)
    v0 = G * v1  # via a0; a1 would give (1 - G)/beta * 0.5 + G * v0 < v0
    assert ps.value(2) == pytest.approx(v2)
    assert ps.value(1) == pytest.approx(v1, rel=1e-9)
    assert ps.value(0) == pytest.approx(v0, rel=1e-9)
    q0 = ps.q_values(0)
    assert q0[1] == pytest.approx((1 - G) / BETA * 0.5 + G * v0, rel=1e-9)
    assert q0[0] > q0[1] and ps.greedy(0) == 0  # Eq. 5.16
    assert ps.greedy(1) == 0 and ps.q_values(1)[1] == 0.0  # the untried a1 keeps initial_q


def test_a_higher_reward_rate_makes_staying_greedy():
    m = _three_states()
    m.add(0, 1, 0, 1.0, 0.0, 5.0, False)  # the mean rate of a1 becomes 2.75: charging pays
    ps = PrioritizedSweeping(m, 2, tolerance=1e-12)
    for s in (0, 1, 2):
        ps.add_region(s)
    ps.sweep(10_000)
    assert ps.greedy(0) == 1
    # alone, the self loop is worth rho / beta (lambda / (1 - gamma) = 1 / beta)
    assert ps.value(0) == pytest.approx(2.75 / BETA, rel=1e-6)


def _random_smdp(rng: np.random.Generator, n_states=12, n_actions=3, n=600) -> SmdpModel:
    m = SmdpModel(BETA)
    for _ in range(n):
        s, a = int(rng.integers(n_states)), int(rng.integers(n_actions))
        s2 = int((s + rng.integers(-2, 3)) % n_states)
        m.add(s, a, s2, float(rng.exponential(1.5)), float(rng.normal(0, 5) * (s2 == 0)),
              float(rng.normal(-0.2, 0.3)), False)
    return m


MODES = ["initial", "elsewhere"]


@pytest.mark.parametrize("untried", MODES)
def test_prioritized_sweeping_converges_to_value_iteration(untried):
    rng = np.random.default_rng(11)
    m = _random_smdp(rng, n=40)  # sparse enough that some actions are untried somewhere
    ps = PrioritizedSweeping(m, 3, initial_q=0.0, tolerance=1e-11, untried=untried)
    for s in sorted(m.regions()):
        ps.add_region(s)
    steps = 0
    while ps.pending:
        steps += ps.sweep(5)
    ref = value_iteration(m, m.regions(), 3, tol=1e-13, untried=untried)
    assert any(len(m.actions(s)) < 3 for s in ref)
    for s, v in ref.items():
        assert ps.value(s) == pytest.approx(v, abs=1e-8)
        assert ps.greedy(s) == int(np.argmax(ps.q_values(s)))
    assert steps > len(ref)  # it really swept, more than one backup per region


@pytest.mark.parametrize("untried", MODES)
def test_incremental_model_with_bounded_backups_ends_at_the_same_values(untried):
    rng = np.random.default_rng(5)
    m = SmdpModel(BETA)
    ps = PrioritizedSweeping(m, 3, tolerance=1e-11, untried=untried)
    for _ in range(600):  # like the robot: one transition, then a few backups
        s, a = int(rng.integers(12)), int(rng.integers(3))
        s2 = int((s + rng.integers(-2, 3)) % 12)
        for r in (s, s2):
            if r not in ps.values:
                ps.add_region(r)
        m.add(s, a, s2, float(rng.exponential(1.5)), float(rng.normal(0, 5) * (s2 == 0)),
              float(rng.normal(-0.2, 0.3)), False)
        ps.touch([s])
        assert ps.sweep(3) <= 3
    while ps.pending:
        ps.sweep(50)
    ref = value_iteration(m, m.regions(), 3, tol=1e-13, untried=untried)
    assert len(ref) == 12
    for s, v in ref.items():
        assert ps.value(s) == pytest.approx(v, abs=1e-8)


def test_highest_priority_is_backed_up_first():
    m = SmdpModel(BETA)
    m.add(0, 0, 0, 1.0, 1.0, 0.0, False)
    m.add(1, 0, 1, 1.0, 50.0, 0.0, False)
    ps = PrioritizedSweeping(m, 1)
    ps.add_region(0)
    ps.add_region(1)
    assert [s for s, _ in ps.queue()] == [1, 0]
    ps.sweep(1)
    assert ps.value(1) > 0.0 and ps.value(0) == 0.0


def _holding_regions() -> SmdpModel:
    """ch8's case (ctf3, six learners, seed 8): region 0 empty-handed, regions 1 and 2 holding.
    From 1 the rich base was tried (30 s, 10,000); from 2, split off later, only a cheap one
    (4 s, 20), 37 times; the rich base never."""
    m = SmdpModel(BETA)
    for s2 in (1, 2) * 5:
        m.add(0, FETCH_A, s2, 8.0, 10.0, -0.1, False)
    for _ in range(4):
        m.add(1, RICH_A, 0, 30.0, 10_000.0, -0.1, False)
        m.add(1, CHEAP_A, 0, 4.0, 20.0, -0.1, False)
    for _ in range(37):
        m.add(2, CHEAP_A, 0, 4.0, 20.0, -0.1, False)
    return m


FETCH_A, CHEAP_A, RICH_A = range(3)


@pytest.mark.parametrize("untried, greedy", [("initial", CHEAP_A), ("elsewhere", RICH_A)])
def test_an_action_never_tried_in_a_region_is_valued_by_what_it_did_elsewhere(untried, greedy):
    m = _holding_regions()
    ps = PrioritizedSweeping(m, 3, tolerance=1e-11, untried=untried)
    for s in (0, 1, 2):
        ps.add_region(s)
    while ps.pending:
        ps.sweep(5)
    q1, q2 = ps.q_values(1), ps.q_values(2)
    assert int(np.argmax(q1)) == RICH_A
    assert ps.greedy(2) == greedy
    if untried == "elsewhere":
        assert q2[RICH_A] == pytest.approx(q1[RICH_A])  # the best the rich base did elsewhere
    else:
        assert q2[RICH_A] == 0.0
    ref = value_iteration(m, m.regions(), 3, tol=1e-13, untried=untried)
    for s, v in ref.items():
        assert ps.value(s) == pytest.approx(v, abs=1e-8)


def test_the_prior_never_lowers_an_untried_action_below_initial_q():
    """Under §7's costs every Q is below 0: an untried action keeps initial_q = 0 (optimistic)."""
    m = SmdpModel(BETA)
    for _ in range(5):
        m.add(0, 0, 1, 3.0, 0.0, -1.0, False)
        m.add(1, 1, 0, 3.0, 0.0, -1.0, False)
    ps = PrioritizedSweeping(m, 2, tolerance=1e-11, untried="elsewhere")
    for s in (0, 1):
        ps.add_region(s)
    while ps.pending:
        ps.sweep(5)
    assert ps.q_values(0)[1] == 0.0 and ps.q_values(1)[0] == 0.0

