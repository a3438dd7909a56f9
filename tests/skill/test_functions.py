"""Skill definition (§6.1.3, §6.2, Def. 6.1-6.5): hand-computed values of the thesis' examples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.errors import SwarmError
from swarm.skill.functions import (
    CONTROL_FUNCTIONS,
    INCREASE_FLOOR,
    BoundSkill,
    ErrorFunction,
    Extremes,
    Feature,
    MissingFeatureError,
    Skill,
    SkillError,
    SumOf,
    decrease,
    from_triples,
    increase,
    keep,
    objects,
    progress,
    status,
    success_levels,
    thresholds,
    triples,
)

# Example 6.1's perception.
I_T = {("ball", "angle"): 10.0, ("ball", "distance"): 0.5, ("goal", "angle"): 90.0, ("goal", "distance"): 2.0}

DEC_ANGLE = ErrorFunction("angle", "decrease")
DEC_DIST = ErrorFunction("distance", "decrease")


def test_perception_as_triples_and_objects():
    assert triples(I_T) == [("ball", "angle", 10.0), ("ball", "distance", 0.5),
                            ("goal", "angle", 90.0), ("goal", "distance", 2.0)]
    assert from_triples(triples(I_T)) == I_T
    assert objects(I_T) == ["ball", "goal"]
    with pytest.raises(SkillError, match="twice"):
        from_triples([("ball", "angle", 1.0), ("ball", "angle", 2.0)])


def test_feature_extracts_and_names_what_is_missing():
    assert Feature("distance").extract(I_T, "goal") == 2.0
    with pytest.raises(MissingFeatureError, match="'color' of object 'ball'") as e:
        Feature("color").extract(I_T, "ball")
    assert isinstance(e.value, KeyError) and isinstance(e.value, SkillError)
    assert isinstance(e.value, SwarmError) and isinstance(e.value, ValueError)


def test_example_6_1_sum_of_extractions():
    f3 = SumOf(((Feature("distance"), "ball"), (Feature("distance"), "goal")))
    assert f3.extract(I_T) == pytest.approx(2.5)
    nested = SumOf(((f3, None), (Feature("angle"), "ball")))
    assert nested.extract(I_T) == pytest.approx(12.5)


def test_control_functions_eq_6_1_to_6_3():
    assert decrease(5.0, -3.0) == 3.0  # |v_j|, v_i ignored
    assert increase(5.0, -4.0) == 0.25  # 1 / |v_j|
    assert increase(0.0, 0.0) == pytest.approx(1.0 / INCREASE_FLOOR)  # floored, finite
    # The thesis' example: 10 m away, approach by delta = 2 m, now at 8 m -> error 0.
    assert keep(10.0, 8.0, 2.0) == 0.0
    assert keep(10.0, 9.0, 2.0) == 1.0
    assert set(CONTROL_FUNCTIONS) == {"decrease", "increase", "keep"}


def test_control_functions_vectorised_agree_with_scalars():
    v_j = np.array([-2.0, -0.5, 0.0, 0.5, 3.0])
    for name, f in CONTROL_FUNCTIONS.items():
        out = f(1.5, v_j, 0.5)
        assert isinstance(out, np.ndarray) and out.shape == v_j.shape, name
        assert np.allclose(out, [f(1.5, float(v), 0.5) for v in v_j]), name
        assert np.all(out >= 0.0), name  # f_c maps to R+ (Def. 6.2)


def test_error_function_fields_name_and_validation():
    assert DEC_DIST.name == "decrease distance"
    assert ErrorFunction("distance", "keep", 2.0).name == "keep distance by 2.0"
    assert ErrorFunction("distance", "keep", 2.0).value(10.0, 8.0) == 0.0
    assert np.allclose(DEC_DIST.value(0.0, np.array([-1.0, 2.0])), [1.0, 2.0])
    with pytest.raises(SkillError, match="unknown control"):
        ErrorFunction("distance", "minimise")
    with pytest.raises(SkillError, match="only 'keep'"):
        ErrorFunction("distance", "decrease", 1.0)


def test_skill_is_a_hashable_named_tuple_of_error_functions():
    s = Skill((DEC_ANGLE, DEC_DIST))
    assert s.name == "decrease angle + decrease distance"
    assert s.features == ("angle", "distance")
    assert Skill([DEC_ANGLE, DEC_DIST]) == s and hash(Skill([DEC_ANGLE, DEC_DIST])) == hash(s)
    assert Skill((DEC_DIST, DEC_ANGLE)) != s  # the tuple is ordered (Def. 6.4)
    assert Skill.from_dict(s.to_dict()) == s
    with pytest.raises(SkillError, match="at least one"):
        Skill(())


def test_bound_skill_W_of_example_6_3():
    # Approach the ball and face it: W = |distance| + |angle| of the current perception.
    a = BoundSkill(Skill((DEC_DIST, DEC_ANGLE)), ("ball", "ball"))
    assert a.name == "decrease distance(ball) + decrease angle(ball)"
    assert a.keys == (("ball", "distance"), ("ball", "angle"))
    now = {("ball", "distance"): 0.3, ("ball", "angle"): -0.1}
    assert a.W(I_T, now) == pytest.approx(0.4)
    # Keep: the reference matters.
    k = BoundSkill(Skill((ErrorFunction("distance", "keep", 2.0),)), ("goal",))
    assert k.W({("goal", "distance"): 10.0}, {("goal", "distance"): 8.5}) == pytest.approx(0.5)
    with pytest.raises(SkillError, match="needs 2 objects"):
        BoundSkill(Skill((DEC_DIST, DEC_ANGLE)), ("ball",))
    with pytest.raises(MissingFeatureError):
        a.W(I_T, {("ball", "distance"): 0.3})


def test_W_predicted_is_W_per_candidate():
    a = BoundSkill(Skill((DEC_DIST, ErrorFunction("angle", "keep", 0.5))), ("ball", "goal"))
    rng = np.random.default_rng(0)
    d, ang = rng.normal(size=7), rng.normal(size=7)
    w = a.W_predicted(I_T, {("ball", "distance"): d, ("goal", "angle"): ang})
    assert w.shape == (7,)
    expected = [a.W(I_T, {("ball", "distance"): x, ("goal", "angle"): y}) for x, y in zip(d, ang)]
    assert np.allclose(w, expected)
    with pytest.raises(SkillError, match="one length"):
        a.W_predicted(I_T, {("ball", "distance"): d, ("goal", "angle"): ang[:3]})


def test_progress_of_fig_6_4():
    c_s, c_a = 0.15, 0.75
    assert progress(0.1, c_s, c_a) == 1.0
    assert progress(0.45, c_s, c_a) == pytest.approx(0.5)
    assert progress(0.8, c_s, c_a) == 0.0
    assert progress(c_s, c_s, c_a) == 1.0 and progress(c_a, c_s, c_a) == 0.0
    w = np.array([0.1, 0.45, 0.8, 0.3])
    assert np.allclose(progress(w, c_s, c_a), [progress(float(x), c_s, c_a) for x in w])
    assert progress(0.3, c_s, c_a) == pytest.approx(0.75)
    with pytest.raises(SkillError, match="C_s < C_a"):
        progress(0.3, 0.75, 0.15)


def test_status_follows_eq_6_5_not_the_typo():
    c_s, c_a = 0.15, 0.75
    assert status(0.1, c_s, c_a) == "success"
    assert status(0.15, c_s, c_a) == "success"  # W <= C_s
    assert status(0.45, c_s, c_a) == "running"  # W > C_s is not success
    assert status(0.75, c_s, c_a) == "failure"  # W >= C_a aborts
    assert status(3.0, c_s, c_a) == "failure"


def test_extremes_per_feature_across_objects():
    ex = Extremes()
    assert not ex.seen("distance")
    with pytest.raises(SkillError, match="never perceived"):
        ex.range("distance")
    ex.update({("ball", "distance"): 2.0, ("goal", "distance"): 5.0, ("ball", "angle"): 0.5})
    ex.update({("ball", "distance"): 0.15, ("goal", "angle"): -1.0, ("goal", "distance"): math.inf})
    assert ex.range("distance") == (0.15, 5.0)  # inf ignored
    assert ex.range("angle") == (-1.0, 0.5)
    assert Extremes.from_dict(ex.to_dict()).to_dict() == ex.to_dict()


def _extremes(**ranges: tuple[float, float]) -> Extremes:
    ex = Extremes()
    for feature, (lo, hi) in ranges.items():
        ex.update({("o", feature): lo})
        ex.update({("o", feature): hi})
    return ex


def test_thresholds_of_decrease_on_constructed_extremes():
    ex = _extremes(angle=(-math.pi, math.pi), distance=(0.15, 5.0))
    tol = 0.05
    c_s, c_a = thresholds(Skill((DEC_DIST,)), ex, tol)
    assert c_s == pytest.approx(0.15 + tol * 4.85) and c_a == pytest.approx(5.0 - tol * 4.85)
    c_s, c_a = thresholds(Skill((DEC_ANGLE,)), ex, tol)
    assert c_s == pytest.approx(tol * 2 * math.pi)  # 0 is in range: best |v| is 0
    assert c_a == pytest.approx(math.pi - tol * 2 * math.pi)
    both = thresholds(BoundSkill(Skill((DEC_ANGLE, DEC_DIST)), ("o", "o")), ex, tol)
    assert both == pytest.approx((tol * 2 * math.pi + 0.15 + tol * 4.85,
                                  math.pi - tol * 2 * math.pi + 5.0 - tol * 4.85))


def test_relative_tolerance_puts_the_success_level_at_the_extreme_not_a_share_of_the_range():
    """tolerance_of = "value": the object's distance in [0.275, 5.685] m (ch7 seed 1) succeeds
    at 0.2805 m, inside the jaws (0.34 m), not at 0.383 m; an angle, whose best value 0 lies
    inside its range, keeps the range's share; the abort end is the same in both readings."""
    ex = _extremes(angle=(-math.pi, math.pi), distance=(0.275, 5.685))
    approach = BoundSkill(Skill((DEC_DIST,)), ("o",))
    c_s, c_a = thresholds(approach, ex, 0.02)
    assert c_s == pytest.approx(0.275 + 0.02 * 5.41)  # 0.383: 4 cm outside the jaws
    c_s_rel, c_a_rel = thresholds(approach, ex, 0.02, relative=True)
    assert c_s_rel == pytest.approx(0.275 * 1.02) and c_a_rel == c_a
    turn = BoundSkill(Skill((DEC_ANGLE,)), ("o",))
    assert thresholds(turn, ex, 0.02, relative=True) == thresholds(turn, ex, 0.02)
    both = BoundSkill(Skill((DEC_ANGLE, DEC_DIST)), ("o", "o"))
    assert success_levels(both, ex, 0.02, relative=True) == pytest.approx(
        (0.02 * 2 * math.pi, 0.275 * 1.02))


def test_extreme_tolerance_takes_the_value_only_where_it_stands_clear_of_zero():
    """tolerance_of = "extreme": the object's nearest 0.275 m (beyond the range's share, 0.108 m)
    succeeds within 2 % of itself; a base's nearest 3 mm keeps the range's share (with "value"
    it would succeed 0.06 mm from the centre, which no carry reaches)."""
    ex = _extremes(angle=(-math.pi, math.pi), distance=(0.275, 5.685))
    approach = BoundSkill(Skill((DEC_DIST,)), ("o",))
    assert thresholds(approach, ex, 0.02, relative="extreme")[0] == pytest.approx(0.275 * 1.02)
    base = _extremes(angle=(-math.pi, math.pi), distance=(0.003, 5.4))
    goal = BoundSkill(Skill((DEC_DIST,)), ("o",))
    assert thresholds(goal, base, 0.02, relative="extreme") == thresholds(goal, base, 0.02)
    assert thresholds(goal, base, 0.02, relative="value")[0] == pytest.approx(0.003 * 1.02)


def test_a_bound_skill_is_calibrated_on_its_own_objects_ranges():
    ex = Extremes()
    for d_ball, d_base in ((0.3, 0.0), (4.0, 5.0)):  # the robot can stand on the base, not the ball
        ex.update({("ball", "distance"): d_ball, ("base", "distance"): d_base})
    assert ex.range("distance") == (0.0, 5.0)
    assert ex.range("distance", "ball") == (0.3, 4.0)
    c_s, c_a = thresholds(BoundSkill(Skill((DEC_DIST,)), ("ball",)), ex, 0.1)
    assert (c_s, c_a) == pytest.approx((0.3 + 0.37, 4.0 - 0.37))
    assert thresholds(BoundSkill(Skill((DEC_DIST,)), ("base",)), ex, 0.1) == pytest.approx((0.5, 4.5))
    assert Extremes.from_dict(ex.to_dict()).to_dict() == ex.to_dict()
    with pytest.raises(SkillError):
        ex.range("distance", "nothing")


def test_thresholds_of_increase_and_keep():
    ex = _extremes(distance=(0.15, 5.0))
    tol = 0.1
    t = tol * 4.85
    c_s, c_a = thresholds(Skill((ErrorFunction("distance", "increase"),)), ex, tol)
    assert c_s == pytest.approx(1 / (5.0 - t)) and c_a == pytest.approx(1 / (0.15 + t))
    inc_angle = Skill((ErrorFunction("angle", "increase"),))
    around_zero = _extremes(angle=(-1.0, 1.0))
    assert thresholds(inc_angle, around_zero, 0.1) == pytest.approx((1 / 0.8, 1 / 0.2))  # |v| = t
    assert thresholds(inc_angle, around_zero, 0.0) == pytest.approx((1.0, 1 / INCREASE_FLOOR))
    c_s, c_a = thresholds(Skill((ErrorFunction("distance", "keep", 1.0),)), ex, tol)
    assert c_s == pytest.approx(t) and c_a == pytest.approx(4.85 * (1 - tol))


def test_thresholds_refuse_what_cannot_be_calibrated():
    with pytest.raises(SkillError, match="never perceived"):
        thresholds(Skill((DEC_DIST,)), Extremes(), 0.05)
    with pytest.raises(SkillError, match="only took the value"):
        thresholds(Skill((DEC_DIST,)), _extremes(distance=(1.0, 1.0)), 0.05)
    with pytest.raises(SkillError, match="smaller tolerance"):  # symmetric range: C_s = C_a at 1/4
        thresholds(Skill((DEC_ANGLE,)), _extremes(angle=(-1.0, 1.0)), 0.3)
    with pytest.raises(SkillError, match="tolerance must be"):
        thresholds(Skill((DEC_DIST,)), _extremes(distance=(0.0, 1.0)), 0.5)
