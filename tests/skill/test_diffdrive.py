"""The diffdrive test bed: geometry and sign conventions, walls, seeded randomness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.skill.diffdrive import DiffDrive, DiffDriveParams, features, wrap_angle

ONE = DiffDriveParams(objects=(("object", 1.0, 0.0),))


def test_driving_forward_reduces_the_distance_to_an_object_ahead():
    robot = DiffDrive()
    ox, oy = 1.5, 1.0  # "object" of the default arena
    before = robot.place(0.0, 0.0, math.atan2(oy, ox))
    assert before[("object", "angle")] == pytest.approx(0.0, abs=1e-12)
    after = robot.step(np.array([1.0, 0.0]))
    step = robot.params.max_speed * robot.params.dt
    assert after[("object", "distance")] == pytest.approx(before[("object", "distance")] - step)
    assert after[("object", "angle")] == pytest.approx(0.0, abs=1e-12)
    back = robot.step(np.array([-1.0, 0.0]))
    assert back[("object", "distance")] == pytest.approx(before[("object", "distance")])


def test_bearing_is_counter_clockwise_positive():
    robot = DiffDrive(DiffDriveParams(objects=(("left", 0.0, 1.0), ("right", 0.0, -1.0),
                                               ("behind", -1.0, 0.0))))
    p = robot.place(0.0, 0.0, 0.0)
    assert p[("left", "angle")] == pytest.approx(math.pi / 2)
    assert p[("right", "angle")] == pytest.approx(-math.pi / 2)
    assert p[("behind", "angle")] == math.pi  # (-pi, pi]: behind is +pi, never -pi
    assert p[("left", "distance")] == pytest.approx(1.0)


def test_turning_left_moves_an_object_ahead_to_negative_bearings():
    robot = DiffDrive(ONE)
    robot.place(0.0, 0.0, 0.0)
    left = robot.step(np.array([0.0, 1.0]))
    turn = robot.params.max_turn * robot.params.dt
    assert left[("object", "angle")] == pytest.approx(-turn)
    assert robot.pose[2] == pytest.approx(turn)
    robot.place(0.0, 0.0, 0.0)
    right = robot.step(np.array([0.0, -0.5]))
    assert right[("object", "angle")] == pytest.approx(turn / 2)


def test_a_finite_response_makes_the_motion_lag_the_command():
    robot = DiffDrive(DiffDriveParams(objects=ONE.objects, response=0.4))
    robot.place(0.0, 0.0, 0.0)
    rates = []
    for w in (1.0, 1.0, 1.0, -1.0, -1.0):
        robot.step(np.array([0.0, w]))
        rates.append(robot.own()["self.w"] / robot.params.max_turn)
    assert rates == pytest.approx([0.4, 0.8, 1.0, 0.6, 0.2])
    assert robot.own()["self.v"] == 0.0
    robot.place(0.0, 0.0, 0.0)  # placing stops the robot
    assert robot.own() == {"self.v": 0.0, "self.w": 0.0}


def test_commands_are_clipped_to_the_limits():
    a, b = DiffDrive(ONE), DiffDrive(ONE)
    a.place(0.0, 0.0, 0.3)
    b.place(0.0, 0.0, 0.3)
    assert a.step(np.array([5.0, -7.0])) == b.step(np.array([1.0, -1.0]))


def test_walls_clamp_the_position():
    robot = DiffDrive(ONE)
    half = robot.params.arena / 2
    robot.place(half - 0.02, 1.0, 0.0)
    robot.step(np.array([1.0, 0.0]))
    assert robot.bumped and robot.pose[0] == half and robot.pose[1] == pytest.approx(1.0)
    for _ in range(20):
        robot.step(np.array([1.0, 0.0]))
    assert robot.pose[0] == half
    robot.place(0.0, -half + 0.01, -math.pi / 2)
    robot.step(np.array([1.0, 0.0]))
    assert robot.bumped and robot.pose[1] == -half
    robot.step(np.array([-1.0, 0.0]))
    assert not robot.bumped and robot.pose[1] > -half


def test_reset_is_seeded_and_keeps_clear_of_objects_and_walls():
    params = DiffDriveParams(noise=0.1)
    a, b = DiffDrive(params), DiffDrive(params)
    pa, pb = a.reset(np.random.default_rng(7)), b.reset(np.random.default_rng(7))
    assert pa == pb
    motors = np.random.default_rng(1).uniform(-1, 1, (50, 2))
    assert [a.step(m) for m in motors] == [b.step(m) for m in motors]  # same noise too
    rng = np.random.default_rng(2)
    half = params.arena / 2 - params.clearance
    for _ in range(200):
        p = a.reset(rng)
        assert np.all(np.abs(a.pose[:2]) <= half) and -math.pi <= a.pose[2] <= math.pi
        assert min(p[(name, "distance")] for name in a.names) >= params.clearance


def test_noise_needs_a_generator():
    robot = DiffDrive(DiffDriveParams(noise=0.1))
    robot.place(0.0, 0.0, 0.0)
    with pytest.raises(RuntimeError, match="reset"):
        robot.step(np.zeros(2))


def test_percept_is_factored_and_features_regroup_it():
    robot = DiffDrive()
    p = robot.place(0.0, 0.0, 0.0)
    assert set(p) == {(o, f) for o in ("object", "yellow") for f in ("angle", "distance")}
    f = features(p)
    assert f["yellow"]["distance"] == p[("yellow", "distance")]
    assert set(f) == {"object", "yellow"} and set(f["object"]) == {"angle", "distance"}


@pytest.mark.parametrize("a, wrapped", [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi),
                                        (3 * math.pi, math.pi), (-0.5 - 2 * math.pi, -0.5)])
def test_wrap_angle(a, wrapped):
    assert wrap_angle(a) == pytest.approx(wrapped)
