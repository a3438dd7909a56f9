"""Robot-centric perception for all robots at once (DESIGN.md "Messages", thesis §8.3, §9.7.1.1).

Pure numpy, no PyBullet: the simulation hands in a snapshot of poses as arrays and gets back one
`Perception` per robot. The geometry (world → robot frame, range and field-of-view masks) is in
small functions that are unit-tested on hand-computed values.

Robot frame: origin on the floor under the chassis centre, x forward along the heading, y to the
left, z up; only the heading (yaw) is used, pitch and roll are ignored (the robots drive on a flat
floor). So an object resting on the floor has z = half its height, and a lifted one more.

Departures from the thesis: the thesis' two laser scanners return id and relative position; here
the sensor is ideal (no noise, no occlusion) within `sensor.range` and `sensor.fov`, and also gives
the relative yaw of objects and robots, which a laser cannot. A robot never perceives itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm.protocol import (
    Perception,
    SeenBase,
    SeenObject,
    SeenRobot,
    SelfState,
    WorldEvent,
)


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def yaw_from_quaternions(q: np.ndarray) -> np.ndarray:
    """Yaw (rotation about z, radians) of each quaternion in a (K, 4) array in PyBullet's x,y,z,w order."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def to_robot_frame(origin_xy: np.ndarray, origin_yaw: np.ndarray,
                   points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of M world points in the frames of N robots.

    origin_xy (N, 2), origin_yaw (N,), points_xy (M, 2) → (x, y), each (N, M): x forward along
    the robot's heading, y to its left.
    """
    origin_xy = np.asarray(origin_xy, dtype=float).reshape(-1, 2)
    points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(origin_yaw, dtype=float).reshape(-1)
    dx = points_xy[None, :, 0] - origin_xy[:, None, 0]
    dy = points_xy[None, :, 1] - origin_xy[:, None, 1]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    # rotation by -yaw: world offset → robot frame
    return c * dx + s * dy, -s * dx + c * dy


def visible_mask(rel_x: np.ndarray, rel_y: np.ndarray, sensor_range: np.ndarray,
                 fov_deg: np.ndarray) -> np.ndarray:
    """Which points (N, M) lie within each robot's range (N,) and field of view (N, degrees).

    The field of view is centred on the heading: a point is seen when its bearing |atan2(y, x)|
    is at most fov/2; fov >= 360 sees all around. Range is inclusive.
    """
    rng = np.asarray(sensor_range, dtype=float).reshape(-1, 1)
    fov = np.asarray(fov_deg, dtype=float).reshape(-1, 1)
    in_range = rel_x * rel_x + rel_y * rel_y <= rng * rng
    bearing = np.abs(np.arctan2(rel_y, rel_x))
    in_fov = (fov >= 360.0) | (bearing <= np.radians(fov) / 2.0 + 1e-12)
    return in_range & in_fov


@dataclass(frozen=True)
class ObjectInfo:
    """Static properties of an object that a robot knows (§9.7.1.1)."""

    id: int
    shape: str
    width: float
    height: float
    mass: float
    friction: float


@dataclass(frozen=True)
class BaseInfo:
    """A base as seen by the sensor: id, centre and radius."""

    id: str
    x: float
    y: float
    radius: float


@dataclass
class Snapshot:
    """Poses of everything at one tick, in the world frame, as arrays in config order.

    `robot_ground_z` is the height of each robot's frame origin (its chassis centre minus the
    chassis centre's resting height), so a robot on the floor has 0.
    """

    robot_xy: np.ndarray  # (N, 2)
    robot_ground_z: np.ndarray  # (N,)
    robot_yaw: np.ndarray  # (N,)
    object_xyz: np.ndarray  # (M, 3)
    object_yaw: np.ndarray  # (M,)


def perceive(tick: int, t: float, snap: Snapshot, robot_ids: Sequence[str],
             sensor_range: np.ndarray, fov_deg: np.ndarray, leds: Sequence[float],
             self_states: Sequence[SelfState], objects: Sequence[ObjectInfo],
             bases: Sequence[BaseInfo], events: Sequence[Sequence[WorldEvent]]
             ) -> dict[str, Perception]:
    """One Perception per robot (in config order) from a snapshot; everything vectorised but the
    final construction of the message objects."""
    n = len(robot_ids)
    xy, yaw, gz = snap.robot_xy, snap.robot_yaw, snap.robot_ground_z

    # objects
    if objects:
        ox, oy = to_robot_frame(xy, yaw, snap.object_xyz[:, :2])
        o_seen = visible_mask(ox, oy, sensor_range, fov_deg)
        oz = snap.object_xyz[None, :, 2] - gz[:, None]
        oyaw = wrap_angle(snap.object_yaw[None, :] - yaw[:, None])
    # bases
    if bases:
        b_xy = np.array([[b.x, b.y] for b in bases], dtype=float)
        bx, by = to_robot_frame(xy, yaw, b_xy)
        b_seen = visible_mask(bx, by, sensor_range, fov_deg)
    # other robots
    if n > 1:
        rx, ry = to_robot_frame(xy, yaw, xy)
        r_seen = visible_mask(rx, ry, sensor_range, fov_deg)
        np.fill_diagonal(r_seen, False)
        rz = gz[None, :] - gz[:, None]
        ryaw = wrap_angle(yaw[None, :] - yaw[:, None])

    out: dict[str, Perception] = {}
    for i, rid in enumerate(robot_ids):
        # .tolist() turns a row into Python floats at once, much faster than float() per value
        seen_o: tuple[SeenObject, ...] = ()
        if objects:
            js = np.flatnonzero(o_seen[i])
            seen_o = tuple(
                SeenObject(o.id, o.shape, o.width, o.height, o.mass, o.friction, x, y, z, a)
                for o, x, y, z, a in zip([objects[j] for j in js], ox[i, js].tolist(),
                                         oy[i, js].tolist(), oz[i, js].tolist(),
                                         oyaw[i, js].tolist()))
        seen_b: tuple[SeenBase, ...] = ()
        if bases:
            js = np.flatnonzero(b_seen[i])
            seen_b = tuple(SeenBase(bases[j].id, x, y, bases[j].radius)
                           for j, x, y in zip(js.tolist(), bx[i, js].tolist(), by[i, js].tolist()))
        seen_r: tuple[SeenRobot, ...] = ()
        if n > 1:
            js = np.flatnonzero(r_seen[i])
            seen_r = tuple(SeenRobot(robot_ids[j], x, y, z, a, float(leds[j]),
                                     self_states[j].gripper, self_states[j].lifted)
                           for j, x, y, z, a in zip(js.tolist(), rx[i, js].tolist(),
                                                    ry[i, js].tolist(), rz[i, js].tolist(),
                                                    ryaw[i, js].tolist()))
        out[rid] = Perception(tick=tick, t=t, self_state=self_states[i], objects=seen_o,
                              bases=seen_b, robots=seen_r, events=tuple(events[i]))
    return out
