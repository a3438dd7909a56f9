"""Exploration behaviours that test the affordances of objects (§9.7: "the exploration is
conducted by means of a set of predefined behaviors"), `controller = "explorer"`.

The robot takes the nearest object it has not explored yet and runs one fixed sequence on it,
each step giving one validity machine (`swarm.affordance.validity`) what it needs:

1. approach it with the gripper open, then keep driving forward into it (pushable);
2. back off, approach again until it sits between the jaws (or the jaws' tips stop the robot),
   close the gripper (seizable);
3. drive backwards with the gripper closed (pullable), open;
4. back off, approach and close again, raise the gripper, wait, lower it (liftable) — after the
   pull, so that an object the lift drops is not missing from the pull;
5. open, back off, and mark the object explored.

What came out is not the controller's business: its `AffordanceObserver` watches the robot itself
(and every robot it sees) and records T / F / ⊥ in the affordance table, the same way for every
robot. A step that cannot be done (the object is lost from view, or the robot is stuck) moves on;
the machines then decide ⊥ or nothing. After `rounds` passes over every object it has seen the
robot stands still.

When it is done (§9.7.2: "the exploration phase stops after each robot has investigated each
object"; `finished`, sent with every command as `Command.done` for the world's stop rule
`--until-explored`): it has tried every object it can reach `rounds` times. "Can reach" (ours,
the thesis does not say): every object it has ever seen (its sensor, §7.1) — an object has been
tried when its sequence ran to the end, however the validity machines judged the steps (T, F
or ⊥), or when the robot gave up on it: the object went out of view during the sequence, or, seen
once and out of view when its turn came, the robot turned on the spot `look_ticks` (one and a
half turns) without seeing it again. Those given up are counted (`given_up`, in the status and
the knowledge), so a run that ends by the rule says how many objects were out of reach. A robot
that has seen no object at all after looking around as long is done too (nothing in reach); with
`rounds` = 0 (a watcher) it is done from the start. Before issue 19 an object seen once and out
of view later was never tried (the robot stood still).
"""

from __future__ import annotations

import math

import numpy as np

from swarm.affordance.observer import AffordanceObserver
from swarm.affordance.table import AffordanceTable
from swarm.config import RobotConfig, Scenario
from swarm.motivation import MotivationState
from swarm.protocol import Command, Perception, SeenObject
from swarm.robot.scripted import steer_to

PUSH_TICKS = 40
"""Driving forward into the object (4 s: the push machine decides within 1.5 s of a stall)."""
CLOSE_TICKS = 8
LIFT_TICKS = 30
LOWER_TICKS = 15
PULL_TICKS = 45
"""Driving backwards with the object (the pull machine needs 0.3 m)."""
BACK_TICKS = 15
APPROACH_TICKS = 150
"""An approach that takes longer than this gives up on the step."""
LOOK_TURNS = 1.5
"""Turns on the spot looking for an object seen before, before giving up on it (module docstring)."""
LOOK_SPEED = 0.6
"""Turn command while looking around."""


class ExplorerController:
    """Runs the exploration sequence on every object in turn (module docstring)."""

    name = "explorer"

    def __init__(self, scenario: Scenario, robot: RobotConfig, rng: np.random.Generator,
                 rounds: int = 1, observer: AffordanceObserver | None = None) -> None:
        self.rng = rng
        m = robot.morphology
        self.front = m.chassis[0] / 2
        self.jaw_depth = m.gripper_length
        self.half_span = m.gripper_span / 2
        self.rounds = rounds
        # slow robots (Tab. 9.2: 0.03 m/s) need longer to push 0.2 m and to pull 0.4 m
        self.push_ticks = max(PUSH_TICKS, math.ceil(0.2 / (0.6 * m.motor_speed) / 0.1))
        self.pull_ticks = max(PULL_TICKS, math.ceil(0.4 / (0.5 * m.motor_speed) / 0.1))
        self.look_ticks = math.ceil(LOOK_TURNS * math.tau / (LOOK_SPEED * m.turn_speed) / 0.1)
        """Ticks of looking around for what it has seen before giving up (module docstring)."""
        self.observer = observer if observer is not None else AffordanceObserver(robot.id)
        """Where its tests are recorded (a learning robot's own observer: one table)."""
        self._done: dict[int, int] = {}
        self._target: int | None = None
        self._phase = "choose"
        self._timer = 0
        self._grip = self._lift = False
        self._pulled = False
        """Whether the pull of this object's sequence is done (the lift comes after a new grip)."""
        self._blocked = 0
        self._looked = 0
        """Ticks it has been looking around for an object to try."""
        self.given_up: set[int] = set()
        """Objects it gave up on (module docstring)."""

    def state(self) -> str:
        return self._phase

    def finished(self) -> bool:
        """Whether it has tried every object it can reach `rounds` times (module docstring)."""
        if self._phase != "choose":
            return False
        if self.rounds == 0:
            return True
        seen = self.observer.objects
        if not seen:
            return self._looked >= self.look_ticks
        return all(self._done.get(o, 0) >= self.rounds for o in seen)

    def status_extra(self) -> dict[str, float]:
        return {**self.observer.status(), "explored": float(sum(self._done.values())),
                "given_up": float(len(self.given_up)), "explore_done": float(self.finished())}

    def knowledge(self) -> dict:
        objects = [{"id": o.id, "shape": o.shape, "width": o.width, "height": o.height, "mass": o.mass,
                    "friction": o.friction} for o in self.observer.objects.values()]
        return {"affordances": self.observer.table.to_dict(), "explored": dict(self._done),
                "objects": sorted(objects, key=lambda o: o["id"]), "given_up": sorted(self.given_up)}

    def restore(self, data: dict) -> None:
        """Continue from `knowledge()`: the affordance table, the tests done per object and the
        properties of the objects seen (their last poses were not saved: 0 until seen again)."""
        self.observer.table = AffordanceTable.from_dict(data["affordances"])
        self._done = {int(k): int(v) for k, v in data["explored"].items()}
        self.given_up = {int(o) for o in data.get("given_up", [])}
        self.observer.objects = {int(o["id"]): SeenObject(
            int(o["id"]), o["shape"], o["width"], o["height"], o["mass"], o["friction"],
            0.0, 0.0, 0.0, 0.0) for o in data.get("objects", [])}

    def _to(self, phase: str, ticks: int = 0) -> None:
        self._phase, self._timer = phase, ticks

    def _object(self, p: Perception) -> SeenObject | None:
        return next((o for o in p.objects if o.id == self._target), None)

    def _aim(self, o: SeenObject, depth: float) -> tuple[float, float]:
        return steer_to(o.x - self.front - depth, o.y, gain=2.5, slow_within=0.4)

    def step(self, p: Perception, motivation: MotivationState | None = None) -> Command:
        self.observer.step(p)
        motor = self._act(p)
        return Command(tick=p.tick, motor=motor, grip=self._grip, lift=self._lift, led=0.0,
                       done=self.finished())

    def _act(self, p: Perception) -> tuple[float, float]:
        self._timer -= 1
        if self._phase == "choose":
            todo = [o for o in p.objects if self._done.get(o.id, 0) < self.rounds]
            if not todo:
                if self.finished():
                    return (0.0, 0.0)
                # nothing seen yet, or what is left is out of view: look around, then give up
                self._looked += 1
                if self._looked >= self.look_ticks:
                    for o in self.observer.objects:
                        if self._done.get(o, 0) < self.rounds:
                            self._done[o] = self.rounds
                            self.given_up.add(o)
                    return (0.0, 0.0)
                return (0.0, LOOK_SPEED)
            self._looked = 0
            self._target = min(todo, key=lambda o: math.hypot(o.x, o.y)).id
            self._to("approach_push", APPROACH_TICKS)
        o = self._object(p)
        if o is None and self._phase not in ("lift", "lower", "pull", "release", "leave", "back"):
            self.given_up.add(self._target)  # lost from view: given up (module docstring)
            self._finish()
            return (0.0, 0.0)
        if self._phase == "approach_push":
            if o.x - self.front <= self.jaw_depth + o.width / 2 and abs(o.y) < self.half_span:
                self._to("push", self.push_ticks)
            elif self._timer <= 0:
                self._to("back", BACK_TICKS)
            return self._aim(o, 0.0)
        if self._phase == "push":
            if self._timer <= 0:
                self._to("back", BACK_TICKS)
            return (0.6, 0.0)
        if self._phase == "back":
            if self._timer <= 0:
                self._to("approach_grip", APPROACH_TICKS)
            return (-0.6, 0.0)
        if self._phase == "approach_grip":
            in_jaws = (self.front <= o.x <= self.front + 0.8 * self.jaw_depth and abs(o.y) < self.half_span)
            me = p.self_state
            # an object too wide for the jaws (its width is known, §9.7.1.1) is pushed ahead of
            # their tips, or stops the robot there: close at the tips, the world decides the rest
            at_tips = (o.width >= 2 * self.half_span - 0.02
                       and o.x - self.front <= self.jaw_depth + o.width / 2 + 0.03 and abs(o.y) < 0.1)
            self._blocked = self._blocked + 1 if me.bumper and abs(me.v) < 0.01 else 0
            if in_jaws or at_tips or self._blocked >= 10 or self._timer <= 0:
                self._blocked = 0
                self._grip = True
                self._to("close", CLOSE_TICKS)
                return (0.0, 0.0)
            return self._aim(o, 0.4 * self.jaw_depth)
        if self._phase == "close":
            if self._timer <= 0:
                if self._pulled:
                    self._lift = True
                    self._to("lift", LIFT_TICKS)
                else:
                    self._to("pull", self.pull_ticks)
            return (0.0, 0.0)
        if self._phase == "pull":
            if self._timer <= 0:
                self._grip = False
                self._pulled = True
                self._to("release", 5)
            return (-0.5, 0.0)
        if self._phase == "release":  # open, then back off and grip again for the lift
            if self._timer <= 0:
                self._to("back", BACK_TICKS)
            return (0.0, 0.0)
        if self._phase == "lift":
            if self._timer <= 0:
                self._lift = False
                self._to("lower", LOWER_TICKS)
            return (0.0, 0.0)
        if self._phase == "lower":
            if self._timer <= 0:
                self._grip = False
                self._to("leave", BACK_TICKS)
            return (0.0, 0.0)
        if self._phase == "leave":
            if self._timer <= 0:
                self._finish()
            return (-0.6, 0.3)
        return (0.0, 0.0)

    def _finish(self) -> None:
        if self._target is not None:
            self._done[self._target] = self._done.get(self._target, 0) + 1
        self._target = None
        self._grip = self._lift = self._pulled = False
        self._to("choose")
