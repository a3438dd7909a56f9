"""RECOGNIZE / RETRIEVE (Alg. 2, 3; Eq. 8.17, 8.22–8.25) on a constructed SMDP."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.imitation.recognize import (
    Step,
    StrategyView,
    merge_action_runs,
    observation_likelihood,
    recognize,
    transition_matrix,
)


def _view() -> StrategyView:
    """Three regions on a line (s0 near x = 0, s1 near 5, s2 near 10; ids 10, 11, 12); action 0
    leads s0 -> s1, action 1 leads s1 -> s2, action 2 was never tried anywhere."""
    obs = np.array([[-1.0], [0.0], [1.0], [4.0], [5.0], [6.0], [9.0], [10.0], [11.0]])
    labels = np.repeat([10, 11, 12], 3)
    table = {(10, 0): {11: 9, 10: 1}, (11, 1): {12: 8, 11: 2}, (10, 1): {10: 1}, (11, 0): {11: 1},
             (12, 0): {12: 1}, (12, 1): {12: 1}}
    T = transition_matrix((10, 11, 12), 3, lambda s2, s, a: table.get((s, a), {}).get(s2, 0.0))
    return StrategyView((10, 11, 12), obs, labels, np.ones(1), T)


def test_transition_matrix_normalises_and_makes_untried_pairs_uniform():
    T = _view().T
    np.testing.assert_allclose(T[0, 0], [0.1, 0.9, 0.0])
    np.testing.assert_allclose(T[2], np.full((3, 3), 1 / 3))


def test_observation_likelihood_weights_the_k_nearest_by_inverse_square_distance():
    view = _view()
    # o = 2.5: neighbours 1 (d 1.5, s0), 4 (d 1.5, s1), 0 (d 2.5, s0)
    p = observation_likelihood(view, np.array([[2.5]]), k=3)[0]
    w0, w1 = 1.5 ** -2 + 2.5 ** -2, 1.5 ** -2
    np.testing.assert_allclose(p, [w0 / (w0 + w1), w1 / (w0 + w1), 0.0])
    # all k neighbours in one region: the indicator of Eq. 8.15
    np.testing.assert_allclose(observation_likelihood(view, np.array([[10.2]]), k=3)[0], [0, 0, 1])
    # an exact match takes all the weight
    np.testing.assert_allclose(observation_likelihood(view, np.array([[4.0]]), k=5)[0], [0, 1, 0])


def _episode():
    """The demonstrator drives from x = 0 to x = 8 in 0.1-s ticks: skill 0 explains the first
    part, skill 1 the second."""
    x = np.arange(9, dtype=float)[:, None]
    times = np.arange(9) * 0.1
    v = np.zeros((9, 3))
    v[1:4, 0] = 0.6
    v[4:, 1] = 0.7
    v[1:, 2] = 0.1
    return x, times, v


def test_viterbi_returns_the_known_path_condensed_into_transitions():
    """Eq. 8.24: s0 s0 s0 s1 s1 s1 s1 s1 s2 -> (s0, a0, s1), (s1, a1, s2)."""
    x, times, v = _episode()
    (trace,) = recognize(_view(), x, times, v, theta_obs=0.3, k=3)
    got = [(s.start, s.end, s.region, s.action, s.next_region) for s in trace]
    assert got == [(0, 3, 10, 0, 11), (3, 8, 11, 1, 12)]


def test_an_unexplainable_stretch_splits_the_result_into_two_traces():
    """Eq. 8.25: no skill explains steps 4 and 5, so recognition restarts at step 6."""
    x, times, v = _episode()
    v[4:6] = 0.05
    first, second = recognize(_view(), x, times, v, theta_obs=0.3, k=3)
    assert [(s.start, s.end, s.region, s.action, s.next_region) for s in first] == [(0, 3, 10, 0, 11)]
    assert [(s.start, s.end, s.region, s.action, s.next_region) for s in second] == [(5, 8, 11, 1, 12)]


def test_a_lone_voted_step_is_no_trace_when_traces_need_two_steps():
    """Steps 4-7 are not understood and step 8 alone is: with min_steps = 2 it is noise."""
    x, times, v = _episode()
    v[4:8] = 0.05
    assert len(recognize(_view(), x, times, v, theta_obs=0.3, k=3)) == 2
    (only,) = recognize(_view(), x, times, v, theta_obs=0.3, k=3, min_steps=2)
    assert [(s.start, s.end) for s in only] == [(0, 3)]


def test_a_region_run_of_one_step_at_the_end_joins_the_interaction_before_it():
    """Path s0 s0 s0 s1 s1 s1 s1 s2 s2: the last run is one step (as when D's region changes in
    the tick before its reward). With min_steps = 2 the step into s2 is part of the carry."""
    _, times, v = _episode()
    x = np.array([0, 0, 0, 5, 5, 5, 5, 10, 10], dtype=float)[:, None]
    (trace,) = recognize(_view(), x, times, v, theta_obs=0.3, k=3)
    assert [(s.start, s.end, s.next_region) for s in trace] == [(0, 3, 11), (3, 7, 12), (7, 8, 12)]
    (trace,) = recognize(_view(), x, times, v, theta_obs=0.3, k=3, min_steps=2)
    assert [(s.start, s.end, s.region, s.action, s.next_region) for s in trace] == [
        (0, 3, 10, 0, 11), (3, 8, 11, 1, 12)]


def test_one_skill_through_several_regions_is_one_interaction_when_runs_are_merged():
    """D drives from x = 0 to x = 10 with one skill (1) through s0, s1 and s2. Eq. 8.24 as
    printed gives one interaction per region run, (s0, a1, s1), (s1, a1, s2), (s2, a1, s2);
    merged by action (`imitator.condense = "action"`) it is one, (s0, a1, s2), from the first
    step to the last, as the imitator's own "a1" would run; a change of skill still starts a
    new one."""
    x = np.array([0, 0, 0, 5, 5, 5, 5, 10, 10, 10, 10], dtype=float)[:, None]
    times = np.arange(11) * 0.1
    v = np.zeros((11, 3))
    v[1:, 1] = 0.7
    (trace,) = recognize(_view(), x, times, v, theta_obs=0.3, k=3)
    assert [(s.start, s.end, s.region, s.action, s.next_region) for s in trace] == [
        (0, 3, 10, 1, 11), (3, 7, 11, 1, 12), (7, 10, 12, 1, 12)]
    assert [(s.start, s.end, s.region, s.action, s.next_region) for s in merge_action_runs(trace)] == [
        (0, 10, 10, 1, 12)]
    x2, t2, v2 = _episode()  # skill 0, then skill 1: two interactions either way
    (two,) = recognize(_view(), x2, t2, v2, theta_obs=0.3, k=3)
    assert merge_action_runs(two) == two


def test_merging_keeps_gaps_and_alternations_apart():
    steps = [Step(0, 3, 10, 1, 11), Step(3, 5, 11, 0, 11), Step(5, 8, 11, 0, 12), Step(9, 12, 12, 0, 10)]
    assert merge_action_runs(steps) == [Step(0, 3, 10, 1, 11), Step(3, 8, 11, 0, 12), Step(9, 12, 12, 0, 10)]
    assert merge_action_runs([]) == []


def test_nothing_understood_gives_no_trace_and_bad_shapes_are_named():
    x, times, v = _episode()
    assert recognize(_view(), x, times, np.zeros_like(v), theta_obs=0.3) == []
    with pytest.raises(ValueError, match="one time and one row"):
        recognize(_view(), x, times[:-1], v, theta_obs=0.3)
    with pytest.raises(ValueError, match="votes for 2 skills"):
        recognize(_view(), x, times, v[:, :2], theta_obs=0.3)


def test_timeline_labels_runs_of_best_skills_and_gaps():
    """Figs. 8.7/8.8: what was seen, step by step; short runs join the one before."""
    from swarm.imitation.recognize import timeline

    v = np.zeros((10, 2))
    v[1:4, 0] = 0.5   # steps 1-3: skill 0
    v[4:6] = 0.001    # steps 4-5: nothing understood
    v[6, 0] = 0.5     # step 6: a one-step blip of skill 0
    v[7:, 1] = 0.5    # steps 7-9: skill 1
    assert timeline(v, theta_obs=0.01) == [(0, 3, 0), (3, 5, -1), (5, 6, 0), (6, 9, 1)]
    assert timeline(v, theta_obs=0.01, min_steps=2) == [(0, 3, 0), (3, 6, -1), (6, 9, 1)]
    assert timeline(v[:1], theta_obs=0.01) == []
