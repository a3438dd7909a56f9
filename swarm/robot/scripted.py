"""Hand-written skills that deliver objects: the thesis' "manual skills" (§7.4, §8.6.1).

Skills: turn towards and approach the nearest free object, seize it between the jaws (and, with
`lift_object`, lift it), push it (held in the closed gripper) to the chosen base, and back off
and turn when blocked or after a delivery. On the way they pass robots standing in their path
(`detour`, keep right; `avoid_robots = false` drives straight at the target, the earlier
skills). Each skill is a small pure function of the
perception returning a motor vector, so the learning controller can later use them as its
action set. The controller is a state machine over them; randomness (which way to turn when
stuck) comes from the robot's own generator.
"""

from __future__ import annotations

import math

import numpy as np

from swarm.config import RobotConfig, Scenario
from swarm.motivation import MotivationState
from swarm.protocol import Command, Perception, SeenBase, SeenObject

STUCK_TICKS = 25
"""Ticks of bumper contact without motion before the robot backs off."""
BACKOFF_TICKS = 12
"""Ticks spent reversing (then as many turning) when backing off."""


def _clip(v: float) -> float:
    return max(-1.0, min(1.0, v))


def steer_to(x: float, y: float, *, gain: float = 2.0, slow_within: float = 0.0) -> tuple[float, float]:
    """Motor vector that turns towards the robot-centric point (x, y) and drives when aligned."""
    angle = math.atan2(y, x)
    turn = _clip(gain * angle)
    align = max(0.0, math.cos(angle)) ** 4 if abs(angle) < 1.0 else 0.0
    dist = math.hypot(x, y)
    # slow down near the target, but keep creeping so that contact is actually made
    forward = align * (max(0.3, min(1.0, dist / slow_within)) if slow_within > 0 else 1.0)
    return (_clip(forward), turn)


PASS_CLEARANCE = 0.6
"""Metres between the centres of two robots passing each other side by side (chassis 0.38 m
wide and 0.56 m long with the gripper; `detour`)."""
LOOKAHEAD = 1.2
"""Metres ahead within which a robot in the way makes the steering detour."""


def detour(robots, x: float, y: float, *, clearance: float = PASS_CLEARANCE,
           lookahead: float = LOOKAHEAD) -> tuple[float, float]:
    """The robot-centric point to steer at on the way to (x, y) with other robots about.

    The nearest robot standing within `lookahead` on the straight line to the target (less
    than `clearance` to either side of it, and nearer than the target) is passed on the side
    away from it, by a point `clearance` beside it; dead ahead it is passed on the right, so
    two robots meeting head-on both keep right and pass. Without it two robots driving at each
    other push until one gives up: ctf3 with six learners, seeds 1 and 8, 3,000 s: 43 of 228
    carries to the black base failed, every one stalled or stuck with another robot within
    1.2 m (41 within 0.7 m)."""
    d = math.hypot(x, y)
    if d < 1e-9:
        return x, y
    ux, uy = x / d, y / d
    best: tuple[float, float] | None = None
    for r in robots:
        along = r.x * ux + r.y * uy
        across = r.y * ux - r.x * uy  # positive: left of the line to the target
        if 0.0 < along < min(lookahead, d - 0.2) and abs(across) < clearance:
            if best is None or along < best[0]:
                best = (along, across)
    if best is None:
        return x, y
    along, across = best
    side = 1.0 if across < -0.1 * clearance else -1.0  # away from it; dead ahead: right
    w_across = across + side * clearance
    return along * ux - w_across * uy, along * uy + w_across * ux


def nearest_free_object(p: Perception, exclude: set[int] = frozenset()) -> SeenObject | None:
    """The nearest seen object that no other seen robot is at (within 0.5 m and nearer than us)."""
    best, best_d = None, math.inf
    for o in p.objects:
        if o.id in exclude:
            continue
        d = math.hypot(o.x, o.y)
        if any(math.hypot(o.x - r.x, o.y - r.y) < min(0.5, 0.8 * d) for r in p.robots):
            continue
        if d < best_d:
            best, best_d = o, d
    return best


class ScriptedController:
    """State machine over the hand-made skills: search, approach, grasp, carry, backoff."""

    name = "scripted"

    def __init__(self, scenario: Scenario, robot: RobotConfig, rng: np.random.Generator):
        self.rng = rng
        m = robot.morphology
        self.front = m.chassis[0] / 2
        self.jaw_depth = m.gripper_length
        self.half_span = m.gripper_span / 2
        self.base_value = {b.id: b.value for b in scenario.world.bases}
        self.target_rule = robot.target_base
        self._state = "search"
        self._timer = 0
        self._stuck = 0
        self._turn_dir = 1.0
        self._grip = False
        self._target: int | None = None
        self._search_ticks = 0
        self.lift_object = robot.lift_object
        self._lift = False
        self.avoid = robot.avoid_robots

    def state(self) -> str:
        return self._state

    def status_extra(self) -> dict[str, float]:
        return {}

    def knowledge(self) -> None:
        """A scripted robot learns nothing."""
        return None

    def restore(self, data: dict | None) -> None:
        """Nothing to bring back."""

    # --------------------------------------------------------------------- skills

    def _in_jaws(self, o: SeenObject) -> bool:
        # the world seizes an object whose centre is between the jaws (gripper.between_jaws)
        return (self.front <= o.x <= self.front + 0.8 * self.jaw_depth
                and abs(o.y) < self.half_span - o.width / 2)

    def _choose_base(self, p: Perception) -> SeenBase | None:
        if not p.bases:
            return None
        if self.target_rule == "nearest":
            return min(p.bases, key=lambda b: math.hypot(b.x, b.y))
        if self.target_rule == "best":
            return max(p.bases, key=lambda b: (self.base_value.get(b.id, 0.0),
                                               -math.hypot(b.x, b.y)))
        return next((b for b in p.bases if b.id == self.target_rule), None)

    # ---------------------------------------------------------------- state machine

    def _to(self, state: str, timer: int = 0) -> None:
        self._state, self._timer = state, timer

    def step(self, p: Perception, motivation: MotivationState | None = None) -> Command:
        """Scripted skills do not consult the motivation; the robot loop shows it on the LED."""
        me = p.self_state
        delivered = any(e.kind == "delivered" for e in p.events)
        moving = abs(me.v) > 0.02 or abs(me.w) > 0.1
        self._stuck = self._stuck + 1 if me.bumper and not moving else 0
        if delivered and self._state != "backoff":
            self._grip = self._lift = False
            self._to("backoff", 2 * BACKOFF_TICKS)
        elif self._stuck > STUCK_TICKS and self._state != "backoff":
            self._grip = self._lift = False
            self._stuck = 0
            self._turn_dir = 1.0 if self.rng.random() < 0.5 else -1.0
            self._to("backoff", 2 * BACKOFF_TICKS)
        motor = self._act(p)
        return Command(tick=p.tick, motor=motor, grip=self._grip, lift=self._lift, led=0.0)

    def _act(self, p: Perception) -> tuple[float, float]:
        me = p.self_state
        if self._state == "backoff":
            self._timer -= 1
            if self._timer <= 0:
                self._to("search")
            return (-0.6, 0.0) if self._timer >= BACKOFF_TICKS else (0.0, self._turn_dir)

        if self._state == "lift":  # stand still until the gripper is up
            if me.gripper != "holding":
                self._grip = self._lift = False
                self._to("search")
            elif me.lifted:
                self._to("carry")
            return (0.0, 0.0)

        if self._state == "carry":
            if me.gripper != "holding":  # lost it: open and go again
                self._grip = self._lift = False
                self._to("search")
                return (0.0, 0.0)
            base = self._choose_base(p)
            if base is None:
                return (0.3, 0.5)
            x, y = detour(p.robots, base.x, base.y) if self.avoid else (base.x, base.y)
            return steer_to(x, y, gain=1.5)

        if self._state == "grasp":
            self._timer -= 1
            if me.gripper == "holding":
                self._lift = self.lift_object
                self._to("lift" if self.lift_object else "carry")
                return (0.0, 0.0)
            if self._timer <= 0:  # closed on nothing: open and approach again
                self._grip = False
                self._to("backoff", BACKOFF_TICKS + 3)
            return (0.0, 0.0)

        obj = nearest_free_object(p)
        if obj is None:
            self._to("search")
            self._search_ticks += 1
            # turn on the spot, now and then drive a little to see elsewhere
            return (0.5, 0.2) if (self._search_ticks // 40) % 2 else (0.0, 0.8)
        self._search_ticks = 0
        if self._in_jaws(obj):
            self._grip = True
            self._to("grasp", 5)
            return (0.0, 0.0)
        self._to("approach")
        # aim at the point where the object sits in the middle of the jaws
        x, y = obj.x - self.front - 0.4 * self.jaw_depth, obj.y
        if self.avoid:
            x, y = detour(p.robots, x, y)
        return steer_to(x, y, gain=2.5, slow_within=0.4)
