from __future__ import annotations

import pytest

from swarm.motivation import MotivationConfig, build
from swarm.motivation.drives import CollectDeliverDrive, PushDrive
from swarm.motivation.layer import MotivationLayer
from tests.motivation.helpers import base, event, obj, perception

VALUES = {"red": 20.0, "yellow": 20.0, "black": 10000.0}


def test_collect_then_deliver_pays_10_then_the_bases_value_as_transition_rewards():
    layer = build(MotivationConfig(drive="collect_deliver"), VALUES)
    s = layer.perceive(perception(0.0, events=[event("start", "")]), "r1")
    assert (s.r, s.rho) == ((0.0,), (0.0,))  # first perception: no step to reward yet
    s = layer.perceive(perception(0.1, events=[event("picked", "r1", 3),
                                               event("picked", "r2", 4)]), "r1")
    assert s.r[0] == pytest.approx(10.0, abs=1e-6)
    assert s.rho[0] == pytest.approx(-0.1)  # the excitation stays a reward rate
    s = layer.perceive(perception(0.2), "r1")
    assert s.r == (0.0,) and s.rho[0] == pytest.approx(-0.1, rel=1e-6)
    s = layer.perceive(perception(0.3, events=[event("delivered", "r1", 3, "black"),
                                               event("dropped", "r1", 3)]), "r1")
    assert s.r[0] == pytest.approx(10000.0, abs=1e-6)
    s = layer.perceive(perception(0.4, events=[event("delivered", "r2", 4, "red")]), "r1")
    assert s.r == (0.0,)  # another robot's delivery pays this one nothing
    s = layer.perceive(perception(0.5, events=[event("picked", "r1", 5)]), "r1")
    s = layer.perceive(perception(0.6, events=[event("delivered", "r1", 5, "red")]), "r1")
    assert s.r[0] == pytest.approx(20.0, abs=1e-6)


def test_section_8_6_2_reaching_an_object_gives_no_reward():
    layer = build(MotivationConfig(drive="collect_deliver", collect_reward=0.0), VALUES)
    layer.perceive(perception(0.0), "r1")
    s = layer.perceive(perception(0.1, events=[event("picked", "r1", 3)]), "r1")
    assert s.r == (0.0,)
    s = layer.perceive(perception(0.2, events=[event("delivered", "r1", 3, "yellow")]), "r1")
    assert s.r[0] == pytest.approx(20.0, abs=1e-6)


def test_push_drive_pays_its_accumulated_motivation_on_reaching_the_goal():
    layer = build(MotivationConfig(drive="push"), {"yellow": 100.0})
    for k in range(20):  # nothing in view: +0.01 per step after the first
        s = layer.perceive(perception(k / 10), "r1")
        assert s.r == (0.0,)
    assert s.mu[0] == pytest.approx(0.19)
    assert s.rho[0] == pytest.approx(-0.1)  # 0.01 per 0.1 s
    s = layer.perceive(perception(2.0, objects=[obj(0.3, 0.0)], bases=[base(0.8, 0.0)]), "r1")
    assert s.mu == (0.0,)
    assert s.r[0] == pytest.approx(0.19) and s.rho == (0.0,)  # |mu_dot| = 1.9/s > theta_R


def test_led_wellbeing_is_minus_mu_for_a_single_unthresholded_drive():
    layer = build(MotivationConfig(drive="push"), {"yellow": 100.0})
    for k in range(5):
        s = layer.perceive(perception(k / 10), "r1")
    assert s.wellbeing == pytest.approx(-s.mu[0]) and s.wellbeing < 0


def two_drives():
    push = PushDrive(goal_base="yellow")
    deliver = CollectDeliverDrive(base_values=VALUES, initial=50.0, threshold=10.0,
                                  excitation=0.0, priority=0.001)
    return MotivationLayer([push, deliver])


def test_active_drive_is_the_least_satisfied_after_priority_scaling():
    layer = two_drives()
    s = layer.perceive(perception(0.0), "r1")
    assert s.mu_p == pytest.approx((0.0, 0.04)) and s.active_name == "collect_deliver"
    for k in range(1, 6):
        s = layer.perceive(perception(k / 10), "r1")
    assert s.mu_p == pytest.approx((0.05, 0.04)) and s.active_name == "push"
    assert s.satisfied == (False, False)
    s = layer.perceive(perception(0.6, events=[event("picked", "r1", 1)]), "r1")
    assert s.mu[1] == 40.0 and s.satisfied == (False, False)
    s = layer.perceive(perception(0.7, events=[event("delivered", "r1", 1, "red"),
                                               event("picked", "r1", 2)]), "r1")
    assert s.mu[1] == 10.0 and s.mu_p[1] == 0.0 and s.satisfied == (False, True)  # on the border
    s = layer.perceive(perception(0.8, events=[event("picked", "r1", 3)]), "r1")
    assert s.mu[1] == 0.0 and s.satisfied == (False, True) and s.active == 0


def test_transition_is_pure_and_step_keeps_the_result():
    layer = two_drives()
    start = layer.state
    f = layer.features(perception(0.0), "r1")
    a = layer.transition(start, f, 0.0)
    b = layer.transition(start, f, 0.0)
    assert a == b and layer.state is start
    assert layer.step(f, 0.0) == a and layer.state == a


def test_time_going_backwards_is_an_error():
    layer = two_drives()
    layer.perceive(perception(1.0), "r1")
    with pytest.raises(ValueError, match="backwards"):
        layer.perceive(perception(0.5), "r1")


def test_same_time_again_changes_only_what_events_change():
    layer = build(MotivationConfig(drive="collect_deliver"), VALUES)
    layer.perceive(perception(1.0), "r1")
    s = layer.perceive(perception(1.0), "r1")
    assert s.r == (0.0,) and s.rho == (0.0,)
    s = layer.perceive(perception(1.0, events=[event("delivered", "r1", 0, "red")]), "r1")
    assert s.r == (20.0,)


def test_layer_arguments_are_checked():
    push = PushDrive(goal_base="yellow")
    with pytest.raises(ValueError, match="at least one drive"):
        MotivationLayer([])
    with pytest.raises(ValueError, match="unique"):
        MotivationLayer([push, push])
    with pytest.raises(ValueError, match="threshold_reward"):
        MotivationLayer([push], threshold_reward=0.0)
    with pytest.raises(ValueError, match="features for 2 drives"):
        MotivationLayer([push]).step([None, None], 0.0)
