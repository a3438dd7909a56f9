"""The vote function of Eq. 8.18 and its accumulation over a transition, Eq. 8.19."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.imitation.votes import transition_votes, votes


def _vote(before: float, after: float, tolerance: float = 0.05) -> float:
    return float(votes(np.array([[before], [after]]), tolerance)[1, 0])


def test_progress_towards_the_optimum_is_weighted_by_the_distance_left():
    assert _vote(0.5, 0.6) == pytest.approx(0.1 / 0.4)
    assert _vote(0.1, 0.2) == pytest.approx(0.1 / 0.8)
    # the same progress counts more near the optimum (Fig. 8.4: the nearer base wins)
    assert _vote(0.7, 0.8) > _vote(0.1, 0.2)


def test_votes_are_clipped_to_the_unit_interval():
    assert _vote(0.2, 0.9) == 1.0  # 0.7 / 0.1 = 7
    assert _vote(0.6, 0.5) == 0.0  # moving away: negative progress
    assert _vote(0.5, 0.5) == 0.0


def test_a_skill_within_tolerance_of_its_optimum_votes_nothing():
    assert _vote(0.9, 0.97, tolerance=0.05) == 0.0
    assert _vote(0.9, 1.0, tolerance=0.05) == 0.0
    assert _vote(0.9, 0.94, tolerance=0.05) == pytest.approx(0.04 / 0.06)


def test_votes_are_vectorised_and_the_first_row_is_zero():
    f = np.array([[0.0, 0.5], [0.5, 0.4], [0.75, 0.99]])
    v = votes(f, 0.05)
    np.testing.assert_allclose(v, [[0, 0], [1.0, 0], [0.25 / 0.25, 0]])
    with pytest.raises(ValueError, match="progress must be"):
        votes(np.zeros(3), 0.05)


def test_transition_votes_are_summed_and_divided_by_the_time_span():
    step = np.array([[0, 0], [0.5, 0.1], [0.5, 0.3], [1.0, 0.0]])
    times = np.array([0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(transition_votes(step, times, 0, 2), [1.0 / 0.2, 0.4 / 0.2])
    np.testing.assert_allclose(transition_votes(step, times, 1, 3), [1.5 / 0.2, 0.3 / 0.2])
