"""Affordance detection from a robot's own perception stream (§9.4, Fig. 9.3 "detect affordances").

Every tick the robot runs the validity machines (`swarm.affordance.validity`) for itself and for
every robot it sees, against every object near that robot, and records each decided test in its
affordance table T^m (Eq. 9.3). Nothing but its own perception is read: its own pose comes from
odometry (its measured speed and turn rate integrated over the perception times), the others'
poses and the objects' positions are its perception of them put into that frame, their gripper
state is what the world lets it see (`SeenRobot.gripper`, `.lifted`), and an object's resting
height follows from its known shape and size (§9.7.1.1: "the robot knows the objects'
individual properties").

Ours: machines exist only for pairs nearer than `ValidityConfig.near` + 1 m (a far object is not
being tested); a pair that leaves that range or view loses its running test.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from swarm.affordance.table import AFFORDANCES, AffordanceTable
from swarm.affordance.validity import MACHINES, PENDING, Machine, Sighting, ValidityConfig
from swarm.protocol import Perception, SeenObject

Result = tuple[str, int, str, bool | None]
"""(robot, object, affordance, T / F / None for ⊥)."""


def rest_height(o: SeenObject) -> float:
    """The object's centre height when it rests on the floor."""
    return o.width / 2 if o.shape == "sphere" else o.height / 2


class Odometry:
    """The robot's pose in its own fixed frame (start: origin, facing +x), from SelfState v, w."""

    def __init__(self) -> None:
        self.x = self.y = self.yaw = 0.0
        self._t: float | None = None

    def update(self, t: float, v: float, w: float) -> None:
        if self._t is not None and t > self._t:
            dt = t - self._t
            mid = self.yaw + 0.5 * w * dt  # midpoint rule for the heading
            self.x += v * dt * math.cos(mid)
            self.y += v * dt * math.sin(mid)
            self.yaw = math.remainder(self.yaw + w * dt, math.tau)
        self._t = t

    def to_fixed(self, x: float, y: float) -> tuple[float, float]:
        """A robot-centric point in the fixed frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + c * x - s * y, self.y + s * x + c * y


class AffordanceObserver:
    """Validity machines for the robot itself and each robot it sees; results into `table`."""

    def __init__(self, robot_id: str, config: ValidityConfig | None = None,
                 table: AffordanceTable | None = None,
                 affordances: tuple[str, ...] = AFFORDANCES,
                 record: Callable[[Result], None] | None = None) -> None:
        unknown = [a for a in affordances if a not in MACHINES]
        if unknown:
            raise ValueError(f"no validity function for {unknown}; known: {', '.join(MACHINES)}")
        self.robot_id = robot_id
        self.config = config or ValidityConfig()
        self.table = table or AffordanceTable(affordances)
        self.affordances = affordances
        self.odometry = Odometry()
        self.record = record
        self._machines: dict[tuple[str, int], list[Machine]] = {}
        self.tests = 0
        """Decided tests (T, F or ⊥) so far."""
        self.objects: dict[int, SeenObject] = {}
        """The last sighting of every object seen (their properties, for clustering)."""

    def step(self, p: Perception) -> list[Result]:
        """Run every machine on this perception; returns the tests decided in it."""
        me = p.self_state
        odo = self.odometry
        odo.update(p.t, me.v, me.w)
        robots = [(self.robot_id, odo.x, odo.y, odo.yaw, me.gripper, me.lifted)]
        for r in p.robots:
            x, y = odo.to_fixed(r.x, r.y)
            robots.append((r.id, x, y, math.remainder(odo.yaw + r.yaw, math.tau), r.gripper, r.lifted))
        objects = [(o, *odo.to_fixed(o.x, o.y)) for o in p.objects]
        for o in p.objects:
            self.objects[o.id] = o
        cfg = self.config
        reach = cfg.near + 1.0
        out: list[Result] = []
        active: set[tuple[str, int]] = set()
        for rid, x, y, yaw, grip, lifted in robots:
            close = [(o, ox, oy) for o, ox, oy in objects if math.hypot(ox - x, oy - y) <= reach]
            sightings = [Sighting(p.t, x, y, yaw, grip, lifted, ox, oy, o.z, rest_height(o),
                                  radius=o.width / 2) for o, ox, oy in close]
            in_zone = sum(s.in_zone(cfg) for s in sightings)
            for (o, _, _), s in zip(close, sightings):
                key = (rid, o.id)
                active.add(key)
                machines = self._machines.get(key)
                if machines is None:
                    machines = self._machines[key] = [MACHINES[a](cfg) for a in self.affordances]
                s = replace(s, sole=in_zone <= 1 or not s.in_zone(cfg))
                for m in machines:
                    result = m.update(s)
                    if result is not PENDING:
                        self.table.record(rid, o.id, m.name, result)
                        self.tests += 1
                        out.append((rid, o.id, m.name, result))
        for key in [k for k in self._machines if k not in active]:
            del self._machines[key]
        if self.record:
            for r in out:
                self.record(r)
        return out

    def status(self) -> dict[str, float]:
        """Numbers for the robot status: decided tests, robots and objects in the table."""
        rows = {r: self.table.explored(r) for r in self.table.robots()}
        return {"affordance_tests": float(self.tests), "affordance_robots": float(len(rows)),
                "affordance_objects": float(rows.get(self.robot_id, 0))}
