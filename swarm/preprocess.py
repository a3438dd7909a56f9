"""The robot's preprocessing of raw perception into the strategy's observation I_s and the skill
layer's perception I_a.

- push (§7.2, Eq. 7.3): I_s = (d_g, alpha_g, d_q, alpha_q): distance and angle to the goal base g
  and to the nearest object q.
- collect_deliver (§8.6): "Distance of robot to the closest object, distance of the closest
  object to the closest goal, and ID of the closest goal" — the goal's id enters as its index in
  the scenario's base list. While the robot holds an object, that object is the closest one
  (distance 0 to the robot), so the second feature is its distance to the nearest goal.
- I_a (§6.1.3, Eq. 7.6): `factored_perception`, the (object id, feature) values of the skill layer.

What is not seen is represented by the sensor range (distances) and pi (angles), so that the
nearest-neighbour abstraction (§5.4) sees "far away" rather than a hole. Pure functions.

The robot uses them as `swarm.robot.preprocess`; they live outside `swarm/robot/` so that a layer's
benchmark (`swarm.imitation.bench`) can see as a robot does without importing the robot process code.
"""

from __future__ import annotations

import math

import numpy as np

from swarm.protocol import Perception


def _nearest(items, default_range: float):
    best, best_d = None, default_range
    for it in items:
        d = math.hypot(it.x, it.y)
        if d < best_d:
            best, best_d = it, d
    return best, best_d


def push_observation(p: Perception, goal_base: str, sensor_range: float,
                     held_at_zero: bool = False) -> np.ndarray:
    """I_s of Eq. 7.3: (d_g, alpha_g, d_q, alpha_q), q the nearest object. With `held_at_zero`
    (`held_observation = "zero"`, config.py) a held object is q at d_q = 0, as §8.6's
    observation has it (`collect_observation`); else at the distance it is seen."""
    g = next((b for b in p.bases if b.id == goal_base), None)
    q, d_q = _nearest(p.objects, sensor_range)
    if held_at_zero and p.self_state.holding >= 0:
        q = next((o for o in p.objects if o.id == p.self_state.holding), q)
        d_q = 0.0
    d_g = math.hypot(g.x, g.y) if g else sensor_range
    a_g = math.atan2(g.y, g.x) if g else math.pi
    a_q = math.atan2(q.y, q.x) if q else math.pi
    return np.array([d_g, a_g, d_q, a_q])


def collect_observation(p: Perception, base_ids: list[str], sensor_range: float) -> np.ndarray:
    """I_s of §8.6: (robot to closest object, that object to its closest goal, goal index)."""
    q, d_q = _nearest(p.objects, sensor_range)
    if p.self_state.holding >= 0:
        held = next((o for o in p.objects if o.id == p.self_state.holding), q)
        q, d_q = held, 0.0
    if q is None or not p.bases:
        return np.array([d_q, sensor_range, -1.0])
    dists = [(math.hypot(b.x - q.x, b.y - q.y), b.id) for b in p.bases]
    d_goal, goal = min(dists)
    return np.array([d_q, d_goal, float(base_ids.index(goal)) if goal in base_ids else -1.0])


def factored_perception(p: Perception, features: tuple[str, ...] = ("angle", "distance")
                        ) -> dict[tuple[str, str], float]:
    """I_a of §6.1.3 / Eq. 7.6: {(object id, feature): value} for the nearest object and each base.

    The object enters under the deictic id "object" (the thesis' "ball"): the nearest object
    that is not in the gripper. The held one is left out: it moves with the robot, so its angle
    and distance do not answer the motors, and as "object" it filled the models' training sets
    with surprising no-change samples until the learned turn rate lost its sign (measured on
    ctf1 with learned skills). Each seen base enters under its own id. "angle" is the bearing
    atan2(y, x) in (-pi, pi] (0 straight ahead, counter-clockwise positive), "distance" the
    distance in metres of the centre; "height" (if asked for) the height of an object's centre above
the floor, and with it the held object enters as "held" (§8.4.3: the ball's height shows
lifting). What is not seen is absent (no triple)."""
    items: list[tuple[str, float, float, float | None]] = []
    q, _ = _nearest([o for o in p.objects if o.id != p.self_state.holding], math.inf)
    if q is not None:
        items.append(("object", q.x, q.y, q.z))
    if "height" in features:
        held = next((o for o in p.objects if o.id == p.self_state.holding), None)
        if held is not None:
            items.append(("held", held.x, held.y, held.z))
    items.extend((b.id, b.x, b.y, None) for b in p.bases)
    out: dict[tuple[str, str], float] = {}
    for name, x, y, z in items:
        if "angle" in features:
            out[(name, "angle")] = math.atan2(y, x)
        if "distance" in features:
            out[(name, "distance")] = math.hypot(x, y)
        if "height" in features and z is not None:
            out[(name, "height")] = z
    return out
