"""Experience stream (Eq. 5.1) in episodes (Fig. 8.9), ids, horizon theta_M (§5.5.5)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.strategy.config import StrategyError
from swarm.strategy.experience import NO_ACTION, Experience


def _walk(exp: Experience, n: int, start: float = 0.0) -> list[int]:
    ids = [exp.append(np.array([start, 0.0]))]
    for k in range(n):
        _, new = exp.record(k % 3, 1.0 + k, float(k), -0.5 * k, k % 2 == 0, np.array([start + k + 1, 0.0]))
        ids.append(new)
    return ids


def test_rows_have_increasing_ids_and_the_pending_row_has_no_action():
    exp = Experience(2)
    ids = _walk(exp, 3)
    assert ids == [0, 1, 2, 3]
    assert exp.actions(np.array(ids)).tolist() == [0, 1, 2, NO_ACTION]
    row = exp.get(1)
    assert (row.action, row.duration, row.reward, row.reward_rate, row.failed) == (1, 2.0, 1.0, -0.5, False)
    assert row.successor == 2 and exp.get(3).successor is None
    np.testing.assert_array_equal(exp.observations(np.array([2])), [[2.0, 0.0]])


def test_imported_episode_is_separate_and_contiguous():
    exp = Experience(2)
    _walk(exp, 2)
    eid, ids = exp.add_episode(np.array([[10.0, 0], [11, 0], [12, 0]]), [1, 2], [1.0, 1.0],
                               [0.0, 5.0], [0.1, 0.2], [False, False], source="robot-b")
    assert exp.open_episode is None
    own2 = exp.begin_episode()
    first = exp.append(np.array([2.0, 0.0]))  # the own stream resumes from its last observation
    _, last = exp.record(0, 1.0, 0.0, 0.0, False, np.array([3.0, 0.0]))
    eps = exp.episodes()
    assert [(e.source, e.first, e.last) for e in eps] == [("own", 0, 2), ("robot-b", 3, 5), ("own", 6, 7)]
    assert eps[1].id == eid and eps[2].id == own2 and (first, last) == (6, 7)
    # a transition never crosses an episode boundary: the last row of each episode has no action
    assert exp.actions(np.array([2, 5])).tolist() == [NO_ACTION, NO_ACTION]
    assert exp.predecessors(np.array([3, 4, 6, 1])).tolist() == [-1, 3, -1, 0]
    assert ids.tolist() == [3, 4, 5]


def test_record_needs_a_pending_observation():
    exp = Experience(2)
    with pytest.raises(StrategyError):
        exp.record(0, 1.0, 0.0, 0.0, False, np.zeros(2))
    exp.append(np.zeros(2))
    with pytest.raises(StrategyError):
        exp.append(np.zeros(2))


def test_horizon_drops_the_oldest_and_keeps_ids_stable():
    exp = Experience(2, horizon=5, capacity=8)
    _walk(exp, 40)  # forces growth and compaction of the buffer
    dropped = []
    while exp.over_horizon():
        dropped.append(exp.drop_oldest().id)
    assert dropped == list(range(36))
    assert len(exp) == 5 and exp.first_id == 36 and exp.last_id == 40
    np.testing.assert_array_equal(exp.observations(exp.ids())[:, 0], np.arange(36, 41))
    assert exp.actions(exp.ids()).tolist() == [0, 1, 2, 0, NO_ACTION]
    with pytest.raises(StrategyError):
        exp.get(3)


def test_long_streams_compact_without_losing_rows():
    exp = Experience(2, capacity=8)
    _walk(exp, 3)
    for _ in range(500):
        exp.record(1, 1.0, 0.0, 0.0, False, np.ones(2))
        exp.drop_oldest()
    assert len(exp) == 4 and exp.first_id == 500
    assert exp.actions(exp.ids()).tolist() == [1, 1, 1, NO_ACTION]


def test_round_trip_through_plain_data():
    exp = Experience(2, horizon=50)
    _walk(exp, 5)
    exp.add_episode(np.zeros((2, 2)), [1], [1.0], [2.0], [0.0], [True], source="b")
    back = Experience.from_dict(exp.to_dict())
    assert back.to_dict() == exp.to_dict()
    assert back.episodes() == exp.episodes()


@pytest.mark.parametrize("seed", range(5))
def test_n_episodes_counts_what_episodes_lists(seed):
    """The status' episode count (kept without building the list) is len(episodes()) after any
    mix of own steps, imports, empty episodes and horizon drops."""
    rng = np.random.default_rng(seed)
    exp = Experience(2, horizon=int(rng.integers(3, 12)), capacity=8)
    for _ in range(300):
        op = rng.integers(5)
        if op == 0:
            exp.begin_episode()
        elif op == 1:
            exp.close_episode()
        elif op == 2:
            m = int(rng.integers(0, 4))
            exp.add_episode(rng.normal(size=(m + 1, 2)), [0] * m, [1.0] * m, [0.0] * m, [0.0] * m,
                            [False] * m, source="b")
        else:
            ep = exp.open_episode
            held = ep is not None and exp._episodes[ep][2] >= exp._episodes[ep][1]
            if held:
                exp.record(1, 1.0, 0.0, 0.0, False, rng.normal(size=2))
            else:
                exp.append(rng.normal(size=2))
        while exp.over_horizon():
            exp.drop_oldest()
        assert exp.n_episodes == len(exp.episodes())
