"""Robot-centric geometry and perception building (world.perception), without PyBullet."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.protocol import SelfState, WorldEvent
from world.perception import (
    BaseInfo,
    ObjectInfo,
    Snapshot,
    perceive,
    to_robot_frame,
    visible_mask,
    wrap_angle,
    yaw_from_quaternions,
)


def test_point_ahead_of_robot_facing_east_is_on_x():
    x, y = to_robot_frame([[1.0, 2.0]], [0.0], [[3.0, 2.0]])
    assert x[0, 0] == pytest.approx(2.0) and y[0, 0] == pytest.approx(0.0)


def test_robot_facing_north_sees_east_point_on_its_right():
    # robot at (1, 1) heading +y; the point (2, 1) is 1 m to its right (negative y)
    x, y = to_robot_frame([[1.0, 1.0]], [math.pi / 2], [[2.0, 1.0]])
    assert x[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert y[0, 0] == pytest.approx(-1.0)


def test_rotated_robot_hand_computed():
    # heading 30°: world offset (1, 1) → x = cos30 + sin30, y = -sin30 + cos30
    a = math.radians(30)
    x, y = to_robot_frame([[0.5, -0.5]], [a], [[1.5, 0.5]])
    assert x[0, 0] == pytest.approx(math.cos(a) + math.sin(a))
    assert y[0, 0] == pytest.approx(math.cos(a) - math.sin(a))


def test_frame_shapes_are_robots_by_points():
    x, y = to_robot_frame(np.zeros((3, 2)), np.zeros(3), np.ones((5, 2)))
    assert x.shape == y.shape == (3, 5)


def test_range_mask_is_inclusive_and_per_robot():
    x = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    y = np.zeros_like(x)
    m = visible_mask(x, y, sensor_range=np.array([2.0, 10.0]), fov_deg=np.array([360.0, 360.0]))
    assert m.tolist() == [[True, True, False], [True, True, True]]


def test_fov_is_centred_on_heading():
    # bearings 0°, 44°, 46°, 180°, -44°
    ang = np.radians([0.0, 44.0, 46.0, 180.0, -44.0])
    x, y = np.cos(ang)[None, :], np.sin(ang)[None, :]
    m = visible_mask(x, y, np.array([5.0]), np.array([90.0]))
    assert m.tolist() == [[True, True, False, False, True]]
    all_round = visible_mask(x, y, np.array([5.0]), np.array([360.0]))
    assert all_round.all()


def test_wrap_angle_range():
    a = wrap_angle(np.array([math.pi, -math.pi, 3 * math.pi / 2, 0.1]))
    assert a.tolist() == pytest.approx([-math.pi, -math.pi, -math.pi / 2, 0.1])


def test_yaw_from_quaternion_about_z():
    q = np.array([[0, 0, math.sin(0.3), math.cos(0.3)], [0, 0, 0, 1]])
    assert yaw_from_quaternions(q).tolist() == pytest.approx([0.6, 0.0])


def _snapshot():
    # robot a at the origin facing +x, robot b at (0, 2) facing -x (yaw pi)
    return Snapshot(robot_xy=np.array([[0.0, 0.0], [0.0, 2.0]]),
                    robot_ground_z=np.array([0.0, 0.01]),
                    robot_yaw=np.array([0.0, math.pi]),
                    object_xyz=np.array([[1.0, 0.5, 0.09], [-3.0, 0.0, 0.09]]),
                    object_yaw=np.array([0.5, 0.0]))


def _selves():
    return [SelfState(0.1, 0.0, "open", False, False), SelfState(0.0, 0.2, "closed", False, True)]


def test_perceive_builds_robot_centric_messages():
    objs = [ObjectInfo(0, "cube", 0.1, 0.18, 2.0, 0.6), ObjectInfo(1, "sphere", 0.2, 0.2, 1.0, 0.9)]
    bases = [BaseInfo("y", 2.0, 0.0, 0.5)]
    ev = WorldEvent("picked", 3, 0.3, robot="a", object=0)
    out = perceive(3, 0.3, _snapshot(), ["a", "b"], np.array([2.5, 10.0]),
                   np.array([180.0, 360.0]), [0.25, -0.5], _selves(), objs, bases, [[ev], []])
    a, b = out["a"], out["b"]
    assert (a.tick, a.t, a.events) == (3, 0.3, (ev,))
    assert b.events == ()
    # a (fov 180, range 2.5): object 0 ahead-left, object 1 behind → not seen
    assert [o.id for o in a.objects] == [0]
    o = a.objects[0]
    assert (o.x, o.y, o.z) == pytest.approx((1.0, 0.5, 0.09))
    assert o.yaw == pytest.approx(0.5)
    assert (o.shape, o.width, o.height, o.mass, o.friction) == ("cube", 0.1, 0.18, 2.0, 0.6)
    # b is at (0, 2): bearing +90°, inside a's 180° field of view (boundary inclusive)
    assert [r.id for r in a.robots] == ["b"]
    rb = a.robots[0]
    assert (rb.x, rb.y, rb.z) == pytest.approx((0.0, 2.0, 0.01), abs=1e-12)
    assert rb.yaw == pytest.approx(-math.pi) and rb.led == -0.5
    assert [(s.id, s.x, s.y, s.radius) for s in a.bases] == [("y", 2.0, 0.0, 0.5)]
    # b faces -x from (0, 2): object 0 at world (1, 0.5) is behind-left, a is ahead-left
    assert [o.id for o in b.objects] == [0, 1]
    ob = b.objects[0]
    assert (ob.x, ob.y) == pytest.approx((-1.0, 1.5))
    assert ob.yaw == pytest.approx(wrap_angle(0.5 - math.pi))
    ra = b.robots[0]
    assert (ra.id, ra.x, ra.y, ra.z, ra.led) == pytest.approx(("a", 0.0, 2.0, -0.01, 0.25))
    assert b.self_state.gripper == "closed"


def test_robot_never_sees_itself_and_nothing_out_of_range():
    out = perceive(0, 0.0, _snapshot(), ["a", "b"], np.array([0.5, 0.5]),
                   np.array([360.0, 360.0]), [0.0, 0.0], _selves(), [], [], [[], []])
    assert out["a"].robots == () and out["b"].robots == ()
    assert out["a"].objects == () and out["a"].bases == ()
