"""Affordance detection from one robot's perception stream (§9.4), on constructed perceptions."""

from __future__ import annotations

import math

import pytest

from swarm.affordance.observer import AffordanceObserver, Odometry, rest_height
from swarm.protocol import Perception, SeenObject, SeenRobot, SelfState


def _ball(oid: int, x: float, y: float) -> SeenObject:
    return SeenObject(oid, "cylinder", 0.12, 0.18, 1.0, 0.6, x, y, 0.09, 0.0)


def test_odometry_integrates_speed_and_turn_rate():
    odo = Odometry()
    for k in range(11):  # 1 s at 0.5 m/s, then a quarter turn in 1 s, then 1 s straight on
        odo.update(0.1 * k, 0.5, 0.0)
    for k in range(11, 21):
        odo.update(0.1 * k, 0.0, math.pi / 2)
    for k in range(21, 31):
        odo.update(0.1 * k, 0.5, 0.0)
    assert (odo.x, odo.y, odo.yaw) == pytest.approx((0.5, 0.5, math.pi / 2), abs=1e-9)
    assert odo.to_fixed(1.0, 0.0) == pytest.approx((0.5, 1.5))


def test_the_robot_sees_itself_push_and_another_robot_seize():
    """Me: drive forward at 0.5 m/s onto object 1 (0.8 m ahead) and keep it 0.35 m ahead: it is
    pushed. Robot d, 2 m to my left facing +x, closes its jaws on object 2 in its zone."""
    obs = AffordanceObserver("me")
    results = []
    for k in range(30):
        t = 0.1 * k
        ahead = max(0.8 - 0.05 * k, 0.35)
        d_grip = "open" if k < 10 else "holding"
        p = Perception(k, t, SelfState(0.5, 0.0, "open", False, False),
                       objects=(_ball(1, ahead, 0.0), _ball(2, 0.3, 2.0)),
                       robots=(SeenRobot("d", 0.0, 2.0, 0.0, 0.0, 0.0, d_grip, False),))
        results += obs.step(p)
    assert ("me", 1, "pushable", True) in results
    assert ("d", 2, "seizable", True) in results
    _, rows = obs.table.rows("me", [1])
    assert rows[0, 2] == 1.0
    st = obs.status()
    assert st["affordance_tests"] == len(results) and st["affordance_robots"] == 2


def test_two_objects_in_the_jaws_are_no_test_and_rest_heights_follow_the_shape():
    obs = AffordanceObserver("me")
    out = []
    for k, grip in enumerate(("open", "closed", "closed", "closed", "closed", "closed", "closed")):
        p = Perception(k, 0.1 * k, SelfState(0.0, 0.0, grip, False, False),
                       objects=(_ball(1, 0.3, 0.05), _ball(2, 0.4, -0.05)))
        out += obs.step(p)
    assert not [r for r in out if r[2] == "seizable" and r[3] is not None]
    assert ("me", 1, "seizable", None) in out, "closed with two objects in the jaws: ⊥"
    assert rest_height(SeenObject(0, "sphere", 0.3, 0.3, 1, 1, 0, 0, 0, 0)) == 0.15
    assert rest_height(_ball(0, 0, 0)) == 0.09
    with pytest.raises(ValueError, match="no validity function for"):
        AffordanceObserver("me", affordances=("kickable",))
