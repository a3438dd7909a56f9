"""Skill manager (§6.2.1): generation, Eq. 6.6 ranking, reliability and Eq. 6.7 binding."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarm.errors import ConfigError
from swarm.skill.functions import BoundSkill, ErrorFunction, Skill, SkillError
from swarm.skill.manager import InterestTracker, ManagerParams, SkillManager, generate

DEC_ANGLE = ErrorFunction("angle", "decrease")
DEC_DIST = ErrorFunction("distance", "decrease")
ANGLE, DIST, BOTH = Skill((DEC_ANGLE,)), Skill((DEC_DIST,)), Skill((DEC_ANGLE, DEC_DIST))


def test_generation_of_section_7_3():
    skills = generate(ManagerParams())  # 2 features x "decrease", up to 2 error functions
    assert skills == [ANGLE, DIST, BOTH]
    assert len(generate(ManagerParams(max_errors=1))) == 2
    # 2 features x 2 controls = 4 aspects: 4 + 6 pairs.
    two = generate(ManagerParams(controls=("decrease", "increase")))
    assert len(two) == 10 and len(set(two)) == 10
    assert all(len(set(s.errors)) == len(s.errors) for s in two)  # no (decrease angle, decrease angle)
    assert Skill((DEC_ANGLE, DEC_ANGLE)) not in generate(ManagerParams(max_errors=4))


def test_params_are_validated():
    with pytest.raises(ConfigError, match="skill.controls"):
        ManagerParams(controls=("minimise",))
    with pytest.raises(ConfigError, match="skill.interest_window"):
        ManagerParams(interest_window=1)
    with pytest.raises(ConfigError, match="reliable_after"):
        ManagerParams(reliable_after=5, max_attempts=4)
    with pytest.raises(ConfigError, match="names one twice"):
        ManagerParams(features=("angle", "angle"))
    assert ManagerParams.from_dict(ManagerParams().to_dict()) == ManagerParams()


def _feed(tracker: InterestTracker, values) -> list[int]:
    """Indices of the values that raised an event on ("ball", "distance")."""
    return [i for i, v in enumerate(values) if tracker.update({("ball", "distance"): float(v)})]


def test_eq_6_6_quiet_on_a_constant_stream():
    assert _feed(InterestTracker(5, 4.0), [2.0] * 50) == []


def test_eq_6_6_quiet_on_bounded_stationary_noise():
    noise = [1.0, 1.3, 0.8, 1.1, 0.9]  # periodic: after the first window nothing is new
    assert _feed(InterestTracker(5, 4.0), noise * 10) == []


def test_eq_6_6_only_once_the_window_is_full():
    assert _feed(InterestTracker(5, 4.0), [0.0, 1.0, 2.0, 3.0, 4.0]) == []  # a ramp, but n = 5 values


def test_eq_6_6_fires_on_a_jump_and_a_new_extreme():
    stream = [1.0, 1.3, 0.8, 1.1, 0.9] * 4 + [6.0] + [1.0, 1.3, 0.8, 1.1, 0.9] * 2
    hits = _feed(InterestTracker(5, 4.0), stream)
    # The jump at 20; at 23 the 0.8 is again new: 6.0 pushed the last 0.8 out of the window of
    # n = 5, and the minimum of Eq. 6.6 is over the last n values only.
    assert hits == [20, 23]
    hits = _feed(InterestTracker(5, 4.0), [1.0, 1.3, 0.8, 1.1, 0.9] * 2 + [0.7])
    assert hits == [10]  # a new minimum, however small the step


def test_eq_6_6_variance_condition_alone():
    # A window spanning [0, 10] with most values at 5: 9.0 is inside the range but far from the
    # mean, so only the variance condition can fire, and it fires only with a small ratio.
    window = [0.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 10.0]
    loose, strict = InterestTracker(8, 1.05), InterestTracker(8, 4.0)
    assert _feed(loose, [*window, 9.0]) == [8]
    assert _feed(strict, [*window, 9.0]) == []


def test_eq_6_6_rare_on_random_noise():
    rng = np.random.default_rng(1)
    tracker = InterestTracker(20, 4.0)
    hits = _feed(tracker, rng.normal(1.0, 0.05, 2000))
    assert len(hits) < 0.15 * 2000  # only new extremes of the window, about 2 / (n + 1)
    assert len(_feed(InterestTracker(20, 4.0), np.linspace(0, 1, 200))) == 180  # a ramp: every value


def test_ranking_follows_the_events():
    m = SkillManager(ManagerParams(interest_window=4))
    rng = np.random.default_rng(2)
    for t in range(60):  # distance ramps (events every step), angle stays put
        m.observe({("ball", "distance"): 5.0 - 0.05 * t, ("ball", "angle"): 0.3,
                   ("ball", "color"): float(rng.normal())})  # untracked feature: no ranking
    assert m.ranking[ANGLE] == 0
    assert m.ranking[DIST] == m.ranking[BOTH] == 56
    assert m.next_to_train() == DIST  # ties with BOTH: generation order
    for t in range(40):  # now the angle swings, growing each step (new extremes)
        m.observe({("goal", "angle"): (-1) ** t * 0.01 * t})
    assert m.ranking[ANGLE] == 36 and m.ranking[BOTH] == 56 + 36
    assert m.next_to_train() == BOTH


def test_reliable_after_consecutive_successes_and_reset_on_failure():
    m = SkillManager(ManagerParams(reliable_after=3, max_attempts=10))
    assert [m.record(DIST, ok) for ok in (True, True, False, True, True)] == [False] * 5
    assert m.streak(DIST) == 2 and m.attempts(DIST) == 5
    assert m.record(DIST, True) is True
    assert m.reliable == [DIST]
    assert m.record(DIST, True) is False  # no second notification
    assert m.record(ANGLE, True) is False and m.record(ANGLE, True) is False
    assert m.record(ANGLE, True) is True
    assert m.reliable == [DIST, ANGLE]
    assert m.next_to_train() == BOTH
    with pytest.raises(SkillError, match="not a candidate"):
        m.record(Skill((ErrorFunction("color", "decrease"),)), True)


def test_give_up_after_max_attempts_and_exhaustion():
    m = SkillManager(ManagerParams(reliable_after=2, max_attempts=4))
    for ok in (True, False, True, False):
        assert m.record(BOTH, ok) is False
    assert m.given_up == [BOTH] and BOTH not in m.reliable
    assert m.record(BOTH, True) is False and m.attempts(BOTH) == 4  # no longer trained
    m.ranking[BOTH] = 99
    assert m.next_to_train() == ANGLE  # a given-up skill is not handed out, however ranked
    assert not m.exhausted()
    m.record(ANGLE, True), m.record(ANGLE, True)
    m.record(DIST, True), m.record(DIST, True)
    assert m.exhausted() and m.next_to_train() is None


def test_eq_6_7_binding_excludes_duplicate_pairs():
    objs = ["ball", "goal"]
    assert SkillManager.bind(ANGLE, objs) == [BoundSkill(ANGLE, ("ball",)), BoundSkill(ANGLE, ("goal",))]
    both = SkillManager.bind(BOTH, objs)
    assert [a.objects for a in both] == [("ball", "ball"), ("ball", "goal"),
                                         ("goal", "ball"), ("goal", "goal")]
    # A hand-made skill naming one error function twice (Example 6.1's kind): the pair
    # (decrease angle, ball) may not appear twice, so only the two mixed allocations remain.
    twice = Skill((DEC_ANGLE, DEC_ANGLE))
    assert [a.objects for a in SkillManager.bind(twice, objs)] == [("ball", "goal"), ("goal", "ball")]
    assert SkillManager.bind(twice, ["ball"]) == []
    assert len(SkillManager.bind(BOTH, ["ball", "goal", "ball"])) == 4  # O is a set


def test_state_round_trip():
    m = SkillManager(ManagerParams(interest_window=3, reliable_after=2, max_attempts=3))
    for t in range(10):
        m.observe({("ball", "distance"): float(t), ("goal", "angle"): float(t % 3)})
    m.record(ANGLE, True), m.record(ANGLE, True)
    m.record(BOTH, False), m.record(BOTH, False), m.record(BOTH, False)
    m.record(DIST, True)
    data = json.loads(json.dumps(m.to_dict()))  # plain JSON data
    r = SkillManager.from_dict(data)
    assert r.to_dict() == m.to_dict()
    assert r.ranking == m.ranking and r.reliable == [ANGLE] and r.given_up == [BOTH]
    assert r.streak(DIST) == 1
    # The restored tracker goes on exactly as the original.
    for t in range(10, 20):
        p = {("ball", "distance"): float(t % 4), ("goal", "angle"): float(t)}
        assert r.tracker.update(p) == m.tracker.update(p)
    with pytest.raises(SkillError, match="version"):
        SkillManager.from_dict({**data, "version": 99})
