"""The Strategy facade: determinism, checkpoints, imported episodes, horizon consistency."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarm.strategy import Strategy, StrategyConfig, StrategyError
from swarm.strategy.experience import OWN
from swarm.strategy.smdp import SmdpModel

MOVES = np.array([(0.0, 0.4), (0.4, 0.0), (0.0, -0.4), (-0.4, 0.0)])


def drive(strategy: Strategy, rng: np.random.Generator, steps: int, pos=None) -> tuple[list[int], np.ndarray]:
    """A noisy point robot in [0, 5]^2: +50 at the goal (4, 4) (then back to a random spot), rate
    -0.2, failure at the walls, durations 0.5-1.5 s."""
    pos = rng.uniform(0, 5, 2) if pos is None else pos
    if len(strategy.model.experience) == 0:
        strategy.observe(pos)
    actions = []
    for _ in range(steps):
        a = strategy.act(pos, rng)
        actions.append(a)
        new = pos + MOVES[a] + rng.normal(0, 0.05, 2)
        failed = bool(np.any(new < 0) or np.any(new > 5))
        pos = np.clip(new, 0, 5)
        r = 0.0
        if np.hypot(*(pos - 4.0)) < 0.6:
            r, pos = 50.0, rng.uniform(0, 5, 2)
        strategy.observe(pos, (r, -0.2), float(rng.uniform(0.5, 1.5)), failed, a, rng)
    return actions, pos


def test_same_seed_and_experience_give_the_same_policy():
    runs = []
    for _ in range(2):
        s = Strategy(2, 4, StrategyConfig(min_split_visits=5))
        actions, _ = drive(s, np.random.default_rng(42), 1500)
        runs.append((actions, json.dumps(s.to_dict())))
    assert runs[0][0] == runs[1][0]
    assert runs[0][1] == runs[1][1]
    assert json.loads(runs[0][1])["counters"]["splits"] > 0  # the heuristics took part
    other = Strategy(2, 4, StrategyConfig(min_split_visits=5))
    assert drive(other, np.random.default_rng(43), 1500)[0] != runs[0][0]


def test_checkpoint_round_trip_continues_identically():
    rng = np.random.default_rng(1)
    s = Strategy(2, 4, StrategyConfig(horizon=400, min_split_visits=5))
    _, pos = drive(s, rng, 800)
    data = json.loads(json.dumps(s.to_dict()))  # plain data only
    back = Strategy.from_dict(data)
    assert back.status() | {"exploration_rate": 0} == s.status() | {"exploration_rate": 0}
    assert back.to_dict() == s.to_dict()
    probe = np.random.default_rng(9).uniform(0, 5, (50, 2))
    assert [back.greedy_action(o) for o in probe] == [s.greedy_action(o) for o in probe]
    assert [back.region(o) for o in probe] == [s.region(o) for o in probe]
    state = rng.bit_generator.state
    a1, _ = drive(s, rng, 300, pos.copy())
    rng.bit_generator.state = state
    a2, _ = drive(back, rng, 300, pos.copy())
    assert a1 == a2


def test_checkpoint_rejects_foreign_or_newer_data():
    data = Strategy(2, 4).to_dict()
    with pytest.raises(StrategyError, match="format"):
        Strategy.from_dict({"format": "pickle"})
    with pytest.raises(StrategyError, match="version"):
        Strategy.from_dict(data | {"version": 99})


def test_imported_episode_is_learned_but_never_joined_to_the_own_stream():
    rng = np.random.default_rng(3)
    s = Strategy(1, 2, StrategyConfig(heuristics=()))
    s.observe(np.array([0.0]))
    s.observe(np.array([1.0]), (0.0, -1.0), 1.0, False, 1, rng)
    # a demonstrator went from 5 to 7 and earned 100 on arrival (Eq. 8.30; failures all False)
    s.import_episode(np.array([[5.0], [6.0], [7.0]]), [1, 1], [1.0, 1.0], [(0.0, 0.0), (100.0, 0.0)],
                     source="robot-b", rng=rng)
    s.observe(np.array([2.0]), (0.0, -1.0), 1.0, False, 1, rng)  # the own stream continues
    eps = s.model.experience.episodes()
    assert [e.source for e in eps] == [OWN, "robot-b", OWN]
    assert [(e.first, e.last) for e in eps] == [(0, 1), (2, 4), (5, 6)]
    obs = s.model.experience.observations(s.model.experience.ids())[:, 0]
    assert obs.tolist() == [0.0, 1.0, 5.0, 6.0, 7.0, 1.0, 2.0]  # resumed from its last observation
    assert s.model.smdp.n_transitions == 4  # 0->1, 5->6, 6->7, 1->2: nothing from 1 to 5 or 7 to 1
    assert s.value(np.array([6.0])) > 50  # the imported reward reached the values


def test_incremental_statistics_equal_a_rebuild_after_horizon_and_splits():
    rng = np.random.default_rng(5)
    s = Strategy(2, 4, StrategyConfig(horizon=300, min_split_visits=5))
    drive(s, rng, 1200)
    m = s.model
    assert m.splits > 0 and len(m.experience) == 300
    fresh = SmdpModel(m.smdp.beta)
    fresh.add_many(*m.transitions(m.experience.ids()))
    assert fresh.n_transitions == m.smdp.n_transitions == 299 - (len(m.experience.episodes()) - 1)
    assert fresh.regions() <= set(m.abstraction.regions) and m.smdp.regions() == fresh.regions()
    for r in m.abstraction.regions:
        assert m.smdp.actions(r) == fresh.actions(r)
        for a in fresh.actions(r):
            assert m.smdp.successors(r, a) == fresh.successors(r, a)
            assert m.smdp.n_sa(r, a) == fresh.n_sa(r, a)
            assert m.smdp.reward_hat(r, a) == pytest.approx(fresh.reward_hat(r, a), rel=1e-9, abs=1e-9)
            assert m.smdp.failure_rate(r, a) == pytest.approx(fresh.failure_rate(r, a))
    assert set(m.sweeping.values) == set(m.abstraction.regions)


def test_exploration_follows_the_failure_rate():
    rng = np.random.default_rng(0)
    s = Strategy(1, 3, StrategyConfig(heuristics=(), epsilon=0.1, epsilon_visits=None))
    s.observe(np.array([0.0]))
    for _ in range(40):  # action 2 is the best, and it always fails
        s.observe(np.array([0.0]), (1.0, 0.0), 1.0, True, 2, rng)
    assert s.greedy_action(np.array([0.0])) == 2
    picks = [s.act(np.array([0.0]), rng) for _ in range(4000)]
    assert np.mean(np.array(picks) == 2) == pytest.approx(0.1, abs=0.02)  # P_f(f = 1) = epsilon
    assert s.status()["exploration_rate"] == pytest.approx(0.9)


def test_masked_failures_feed_the_heuristics_but_not_p_f():
    """Failures recorded as masked rows (the action could not start) count for the failure
    rate the heuristics read, but P_f reads the executed traces only: an action that never
    failed when executed is exploited at 1 - epsilon. The flag survives a checkpoint."""
    rng = np.random.default_rng(0)
    o = np.array([0.0])
    rates = {}
    for masked in (False, True):
        s = Strategy(1, 3, StrategyConfig(heuristics=(), epsilon=0.1, epsilon_visits=None))
        s.observe(o)
        for k in range(40):  # action 2 is the best; it fails half the time, when it cannot start
            failed = k % 2 == 1
            s.observe(o, (0.0, 0.0) if failed else (1.0, 0.0), 1.0, failed, 2, rng,
                      masked=masked and failed)
        assert s.greedy_action(o) == 2
        assert s.model.smdp.failure_rate(s.region(o), 2) == pytest.approx(0.5)
        rates[masked] = np.mean(np.array([s.act(o, rng) for _ in range(4000)]) == 2)
        back = Strategy.from_dict(json.loads(json.dumps(s.to_dict())))
        assert back.model.experience.masked(back.model.experience.ids()).sum() == 20 * masked
        assert back._masked_seen == masked
    assert rates[False] == pytest.approx(0.5, abs=0.03)  # P_f(f = 1/2)
    assert rates[True] == pytest.approx(0.9, abs=0.02)  # P_f(f = 0) = 1 - epsilon


def test_only_available_actions_are_chosen_greedy_or_exploring():
    rng = np.random.default_rng(0)
    s = Strategy(1, 4, StrategyConfig(heuristics=(), epsilon=0.2, epsilon_visits=None))
    s.observe(np.array([0.0]))
    for _ in range(20):  # action 3 is the best by far, action 1 the next
        s.observe(np.array([0.0]), (100.0, 0.0), 1.0, False, 3, rng)
        s.observe(np.array([0.0]), (10.0, 0.0), 1.0, False, 1, rng)
    o = np.array([0.0])
    allowed = np.array([True, True, True, False])
    picks = np.array([s.act(o, rng, allowed) for _ in range(3000)])
    assert not np.any(picks == 3)
    assert np.mean(picks == 1) == pytest.approx(0.8, abs=0.03)  # the best available is greedy
    assert np.mean(picks == 0) == pytest.approx(0.1, abs=0.02)  # the rest share epsilon
    assert [s.act(o, rng, np.array([False, False, True, False])) for _ in range(20)] == [2] * 20
    # all available is the unrestricted choice, draw for draw
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    assert ([s.act(o, a) for _ in range(200)]
            == [s.act(o, b, np.ones(4, dtype=bool)) for _ in range(200)])
    with pytest.raises(StrategyError, match="available"):
        s.act(o, rng, np.zeros(4, dtype=bool))


def test_bad_input_is_a_strategy_error():
    s = Strategy(2, 3)
    with pytest.raises(StrategyError, match="no episode"):
        s.observe(np.zeros(2), (0.0, 0.0), 1.0, False, 0)
    s.observe(np.zeros(2))
    for bad in [dict(action=3), dict(action=-1), dict(action=1, duration=-1.0),
                dict(action=1, reward_split=(float("nan"), 0.0))]:
        with pytest.raises(StrategyError):
            s.observe(np.zeros(2), **bad)
    with pytest.raises(StrategyError, match="finite"):
        s.observe(np.array([0.0, np.inf]))
    with pytest.raises(StrategyError):
        s.act(np.zeros(3), np.random.default_rng(0))
    with pytest.raises(StrategyError):
        Strategy(2, 3, StrategyConfig(observation_scale=(1.0,)))


def test_status_and_growing_action_set():
    s = Strategy(2, 2)
    assert s.act(np.zeros(2), np.random.default_rng(0)) in (0, 1)  # nothing known: random
    drive(s, np.random.default_rng(2), 50)
    st = s.status()
    assert {"regions", "experience", "exploration_rate", "transitions", "splits"} <= set(st)
    assert st["experience"] == 51 and all(isinstance(v, float) for v in st.values())
    s.add_actions(2)
    assert s.n_actions == 4 and len(s.model.sweeping.q_values(0 if s.n_regions == 1 else
                                                           s.model.abstraction.regions[0])) == 4


def test_a_strategy_made_before_its_skills_waits_for_actions():
    # §6.1.1: a robot with learned skills has its strategy from the start, with no actions
    s = Strategy(2, 0)
    with pytest.raises(StrategyError, match="no actions yet"):
        s.act(np.zeros(2), np.random.default_rng(0))
    assert s.status()["regions"] == 0.0
    s = Strategy.from_dict(s.to_dict())
    s.add_actions(2)
    assert s.n_actions == 2 and s.act(np.zeros(2), np.random.default_rng(0)) in (0, 1)
    with pytest.raises(StrategyError, match="n_actions >= 0"):
        Strategy(2, -1)
