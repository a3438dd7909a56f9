from __future__ import annotations

import math

import pytest

from swarm.motivation.preprocess import (
    NO_OBJECT,
    OwnEvent,
    base_distance,
    collected,
    delivered,
    nearest_object,
    own_events,
    push_features,
)
from tests.motivation.helpers import base, event, obj, perception


def test_push_features_are_distances_and_angle_of_eq_7_1():
    p = perception(objects=[obj(3.0, 4.0, 7), obj(0.0, 2.0, 8), obj(-1.0, -1.5, 9)],
                   bases=[base(6.0, 8.0), base(1.0, 0.0, "red")])
    f = push_features(p, "yellow")
    assert f.d_g == pytest.approx(10.0)
    assert f.d_q == pytest.approx(math.hypot(1.0, 1.5))
    assert f.alpha_q == pytest.approx(math.atan2(-1.5, -1.0))  # behind, to the right
    assert f.q == 9


def test_angle_is_positive_to_the_left():
    assert nearest_object(perception(objects=[obj(1.0, 1.0)]))[1] == pytest.approx(math.pi / 4)
    assert nearest_object(perception(objects=[obj(1.0, -1.0)]))[1] == pytest.approx(-math.pi / 4)


def test_nothing_seen_is_infinitely_far_and_straight_behind():
    f = push_features(perception(), "yellow")
    assert f == (math.inf, math.inf, math.pi, NO_OBJECT)
    assert base_distance(perception(bases=[base(1.0, 0.0, "red")]), "yellow") == math.inf


def test_equal_distances_take_the_first_object():
    assert nearest_object(perception(objects=[obj(0.0, 1.0, 4), obj(1.0, 0.0, 5)]))[2] == 4


def test_own_events_are_this_robots_picks_and_deliveries_in_order():
    p = perception(events=[event("picked", "r1", 3), event("picked", "r2", 4),
                           event("dropped", "r1", 3), event("delivered", "r1", 3, "black"),
                           event("delivered", "r2", 4, "red"), event("respawned", "", 3)])
    assert own_events(p, "r1") == (OwnEvent("picked", 3, ""), OwnEvent("delivered", 3, "black"))
    assert collected(p, "r1") == (3,)
    assert collected(p, "r2") == (4,)
    assert delivered(p, "r1") == ((3, "black"),)
    assert delivered(p, "r3") == ()
