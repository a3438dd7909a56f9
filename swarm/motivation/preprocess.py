"""Preprocessing of the raw perception I into the motivation features I_m (§4.2, §7.1, §8.6).

Pure functions of a `Perception`. Positions are robot-centric (x forward, y left, metres); an
angle is atan2(y, x) in radians, 0 straight ahead, positive to the left.

- `push_features`: I_m = (d_g, d_q, alpha_q) of Eq. 7.1, plus the id of the object q so that the
  push drive can tell when "the nearest object" becomes another object.
- `collected` / `delivered` / `own_events`: what the collect-and-deliver drive of §8.6 needs,
  read from the perception's world events that name this robot.

Nothing seen: a base that is not in view is at distance `inf`; with no object in view d_q = `inf`
and alpha_q = `pi` (straight behind), so that no "object in front" test of Eq. 7.2 can hold.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from swarm.protocol import Perception

NO_OBJECT = -1
"""Object id reported when no object is in view."""


class PushFeatures(NamedTuple):
    """I_m = (d_g, d_q, alpha_q) of Eq. 7.1, and the id q of the object they refer to."""

    d_g: float
    """Distance from the robot to the centre of the goal base, m (`inf`: base not in view)."""
    d_q: float
    """Distance from the robot to the nearest object's centre, m (`inf`: no object in view)."""
    alpha_q: float
    """Angle to the nearest object, rad in (-pi, pi] (`pi`: no object in view)."""
    q: int = NO_OBJECT
    """Id of the nearest object (`NO_OBJECT`: none in view)."""


class OwnEvent(NamedTuple):
    """A world event that names this robot: kind, object id, base id ("" if none)."""

    kind: str
    object: int
    base: str = ""


def base_distance(p: Perception, base_id: str) -> float:
    """Distance from the robot to the centre of base `base_id`; `inf` if it is not in view."""
    for b in p.bases:
        if b.id == base_id:
            return math.hypot(b.x, b.y)
    return math.inf


def nearest_object(p: Perception) -> tuple[float, float, int]:
    """(d_q, alpha_q, q) of the nearest object in view (2-D, ground plane); (inf, pi, -1) if none."""
    if not p.objects:
        return math.inf, math.pi, NO_OBJECT
    xy = np.array([(o.x, o.y) for o in p.objects], dtype=float)
    d = np.hypot(xy[:, 0], xy[:, 1])
    i = int(np.argmin(d))  # first of equals: objects come in the world's fixed order
    return float(d[i]), math.atan2(xy[i, 1], xy[i, 0]), p.objects[i].id


def push_features(p: Perception, goal_base_id: str) -> PushFeatures:
    """I_m = (d_g, d_q, alpha_q) of Eq. 7.1 for the goal base `goal_base_id` (§7.1)."""
    d_q, alpha_q, q = nearest_object(p)
    return PushFeatures(base_distance(p, goal_base_id), d_q, alpha_q, q)


def own_events(p: Perception, robot_id: str,
               kinds: tuple[str, ...] = ("picked", "delivered")) -> tuple[OwnEvent, ...]:
    """This robot's events of the given kinds since the last perception, in the world's order."""
    return tuple(OwnEvent(e.kind, e.object, e.base) for e in p.events
                 if e.robot == robot_id and e.kind in kinds)


def collected(p: Perception, robot_id: str) -> tuple[int, ...]:
    """Ids of the objects this robot collected (its gripper seized them) this tick (§8.6.1)."""
    return tuple(e.object for e in own_events(p, robot_id, ("picked",)))


def delivered(p: Perception, robot_id: str) -> tuple[tuple[int, str], ...]:
    """(object id, base id) of each delivery credited to this robot this tick (§8.6.1)."""
    return tuple((e.object, e.base) for e in own_events(p, robot_id, ("delivered",)))
