from __future__ import annotations

import math

import pytest

from swarm.motivation.drives import RESERVE_DELIVERIES, CollectDeliverDrive, PushDrive
from swarm.motivation.preprocess import NO_OBJECT, OwnEvent, PushFeatures

DEG = math.pi / 180
AHEAD = 5 * DEG  # |alpha_q| < 20 deg
BEHIND = math.pi


def run(drive, steps, mu=None, memory=None):
    """mu after each (t, features) step, starting from the drive's initial state."""
    mu = drive.initial if mu is None else mu
    memory = drive.initial_memory() if memory is None else memory
    prev_t, out = None, []
    for t, f in steps:
        mu, memory = drive.value(f, t, prev_t, mu, memory)
        prev_t = t
        out.append(mu)
    return out


def far(d_q=3.0, alpha=BEHIND, q=1, d_g=5.0):
    return PushFeatures(d_g, d_q, alpha, q)


# ------------------------------------------------------------------ Eq. 7.2


def test_eq_7_2_otherwise_branch_adds_0_01_per_step():
    drive = PushDrive(goal_base="yellow")
    assert run(drive, [(0.0, far()), (0.1, far()), (0.2, far()), (0.5, far())]) == \
        pytest.approx([0.0, 0.01, 0.02, 0.03])  # per step, whatever the step's length


def test_eq_7_2_middle_branch_falls_with_the_closing_speed_and_clips_at_0():
    drive = PushDrive(goal_base="yellow")
    mu = run(drive, [(0.0, far()), (0.1, far()), (0.2, far()), (0.3, far()),   # 0.03
                     (0.4, far(2.0, AHEAD, q=2)),   # q newly nearest: no previous d_q, no change
                     (0.5, far(1.9, AHEAD, q=2)),   # closing 1 m/s: -0.01
                     (0.6, far(1.95, -AHEAD, q=2)),  # receding 0.5 m/s: +0.005
                     (0.8, far(1.45, AHEAD, q=2)),  # closing 2.5 m/s over 0.2 s: -0.025
                     (0.9, far(1.0, AHEAD, q=2))])  # closing 4.5 m/s: -0.045, clipped at 0
    assert mu == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.03, 0.02, 0.025, 0.0, 0.0])


def test_eq_7_2_is_zero_at_the_goal_with_the_object_in_the_gripper():
    drive = PushDrive(goal_base="yellow")
    inside = PushFeatures(d_g=0.9, d_q=0.4, alpha_q=19 * DEG, q=1)
    assert run(drive, [(0.0, far()), (1.0, inside)], mu=4.2) == [4.2, 0.0]


@pytest.mark.parametrize("f", [PushFeatures(1.0, 0.4, AHEAD, 1),    # d_g not < 1 m
                               PushFeatures(0.9, 0.5, AHEAD, 1),    # d_q not < 0.5 m
                               PushFeatures(0.9, 0.4, 20 * DEG, 1)])  # |alpha_q| not < 20 deg
def test_eq_7_2_goal_branch_needs_all_three_strict_conditions(f):
    drive = PushDrive(goal_base="yellow")
    assert run(drive, [(0.0, f), (0.1, f)], mu=1.0)[-1] > 0.9


def test_eq_7_2_at_exactly_20_degrees_the_object_is_not_in_front():
    drive = PushDrive(goal_base="yellow")
    mu = run(drive, [(0.0, far(2.0, 20 * DEG)), (0.1, far(1.9, 20 * DEG))], mu=1.0)
    assert mu[-1] == pytest.approx(1.01)  # otherwise branch, not the approach


def test_a_different_nearest_object_gives_no_approach_term():
    drive = PushDrive(goal_base="yellow")
    mu = run(drive, [(0.0, far(2.0, AHEAD, q=1)), (0.1, far(1.0, AHEAD, q=2))], mu=1.0)
    assert mu == [1.0, 1.0]


def test_approach_gain_sign_gives_the_literal_reading():
    literal = PushDrive(goal_base="yellow", approach_gain=-0.01)
    mu = run(literal, [(0.0, far(2.0, AHEAD)), (0.1, far(1.9, AHEAD))], mu=1.0)
    assert mu[-1] == pytest.approx(1.01)  # closing in raises mu


def test_push_memory_forgets_an_object_out_of_view():
    drive = PushDrive(goal_base="yellow")
    _, memory = drive.value(PushFeatures(5.0, math.inf, math.pi, NO_OBJECT), 0.0, None, 0.0,
                            drive.initial_memory())
    assert memory == {"d_q": None, "q": NO_OBJECT}


def test_time_going_backwards_is_an_error():
    drive = PushDrive(goal_base="yellow")
    with pytest.raises(ValueError, match="backwards"):
        drive.value(far(), 0.5, 1.0, 0.0, drive.initial_memory())


@pytest.mark.parametrize("kwargs", [{"threshold": -1.0}, {"priority": 0.0},
                                    {"excitation": -0.1}, {"initial": math.nan},
                                    {"angle": 4.0}, {"goal_base": ""}])
def test_drive_parameters_are_checked(kwargs):
    with pytest.raises(ValueError):
        PushDrive(**{"goal_base": "yellow", **kwargs})


# ------------------------------------------------------------------ excitation (§4.2.1)


def test_excitation_adds_its_rate_times_the_elapsed_simulated_time():
    drive = CollectDeliverDrive(base_values={}, excitation=0.5, initial=1.0)
    assert run(drive, [(2.0, ()), (2.1, ()), (3.0, ()), (5.0, ())]) == \
        pytest.approx([1.0, 1.05, 1.5, 2.5])


def test_excitation_applies_before_the_push_drive_and_not_at_the_goal():
    drive = PushDrive(goal_base="yellow", excitation=1.0)
    inside = PushFeatures(0.5, 0.3, 0.0, 1)
    assert run(drive, [(0.0, far()), (0.5, far()), (1.0, inside)]) == pytest.approx([0.0, 0.51, 0.0])


# ------------------------------------------------------------------ collect and deliver (§8.6)

VALUES = {"red": 20.0, "yellow": 20.0, "black": 10000.0}


def pick(o=0):
    return OwnEvent("picked", o)


def deliver(base, o=0):
    return OwnEvent("delivered", o, base)


def test_collect_and_deliver_fall_by_the_reward_of_each_event():
    drive = CollectDeliverDrive(base_values=VALUES, excitation=0.0, initial=20000.0)
    mu = run(drive, [(0.0, ()), (0.1, (pick(),)), (0.2, ()), (0.3, (deliver("red"),)),
                     (0.4, (pick(1),)), (0.5, (deliver("black", 1),))])
    assert mu == [20000.0, 19990.0, 19990.0, 19970.0, 19960.0, 9960.0]


def test_section_8_6_2_collect_reward_zero_pays_only_deliveries():
    drive = CollectDeliverDrive(base_values=VALUES, collect_reward=0.0, excitation=0.0, initial=100.0)
    assert run(drive, [(0.0, (pick(),)), (0.1, (deliver("yellow"),))]) == [100.0, 80.0]


def test_re_seizing_the_same_object_pays_once_until_a_delivery():
    drive = CollectDeliverDrive(base_values=VALUES, excitation=0.0, initial=1000.0)
    mu = run(drive, [(0.0, (pick(3),)), (0.1, (pick(3),)), (0.2, (pick(4),)),
                     (0.3, (deliver("red", 4),)), (0.4, (pick(3),))])
    assert mu == [990.0, 990.0, 980.0, 960.0, 950.0]
    every_time = CollectDeliverDrive(base_values=VALUES, excitation=0.0, initial=1000.0,
                                     collect_once=False)
    assert run(every_time, [(0.0, (pick(3),)), (0.1, (pick(3),))]) == [990.0, 980.0]


def test_default_reserve_pays_1000_best_cycles_and_a_spent_reserve_clips_at_0():
    drive = CollectDeliverDrive(base_values=VALUES)
    assert drive.initial == RESERVE_DELIVERIES * (10.0 + 10000.0)
    poor = CollectDeliverDrive(base_values=VALUES, excitation=0.0, initial=15.0)
    assert run(poor, [(0.0, (pick(),)), (0.1, (deliver("black"),))]) == [5.0, 0.0]


def test_delivery_to_an_unknown_base_is_an_error_naming_it():
    drive = CollectDeliverDrive(base_values=VALUES)
    with pytest.raises(ValueError, match="'blue'.*black, red, yellow"):
        run(drive, [(0.0, (deliver("blue"),))])


def test_base_values_are_copied_and_read_only():
    values = dict(VALUES)
    drive = CollectDeliverDrive(base_values=values)
    values["red"] = 1.0
    assert drive.base_values["red"] == 20.0
    with pytest.raises(TypeError):
        drive.base_values["red"] = 5.0  # type: ignore[index]
