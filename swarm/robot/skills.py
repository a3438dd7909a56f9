"""Hand-made skills as SMDP actions: the thesis' "manual skills" (§7.4, §8.6.1).

§8.6.1: "The robots have predefined skills ...: approach the nearest object, approach the red
base, approach the yellow base, and approach the black base." Each skill runs tick by tick from
the perception alone and ends in success or failure, which is what the strategy layer needs of
an action (a symbol with a duration and a failure signal f, Eq. 5.1):

- `ApproachObject`: turn towards the nearest free object, drive up until it sits between the
  jaws and close the gripper; success when the gripper holds it; failure when nothing is seen
  for a while, the grasp closes on nothing, the robot is stuck or the time limit passes.
- `ApproachBase(b)`: drive to base b (carrying what the gripper holds); success when the robot
  delivered an object there, or, with nothing held, when it stands on the base; failure when it
  loses the object it carried, cannot see the base, is stuck or the time limit passes. The
  gripper opens at the end.

The steering reuses the scripted controller's functions, so the "manual skills" condition and
the scripted robots behave alike. Pure: no I/O, no clock (time is `Perception.t`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from swarm.config import RobotConfig
from swarm.protocol import Perception
from swarm.robot.scripted import nearest_free_object, steer_to

RUNNING, SUCCESS, FAILURE = "running", "success", "failure"


@dataclass(frozen=True)
class SkillStep:
    """One tick of a skill: the motor vector, the gripper, and whether the skill ended."""

    motor: tuple[float, float]
    grip: bool
    status: str = RUNNING
    lift: bool = False


@dataclass
class _Common:
    """What every manual skill tracks: its start time, blind and stuck counters."""

    time_limit: float = 60.0
    """Simulated seconds after which the skill gives up (failure)."""
    blind_limit: int = 60
    """Ticks without seeing its target before it gives up."""
    stuck_limit: int = 40
    """Ticks of bumper contact without motion before it gives up."""

    def _reset(self, p: Perception) -> None:
        self._t0 = p.t
        self._blind = 0
        self._stuck = 0

    def _common_failure(self, p: Perception, seen: bool) -> bool:
        me = p.self_state
        self._blind = 0 if seen else self._blind + 1
        moving = abs(me.v) > 0.02 or abs(me.w) > 0.1
        self._stuck = self._stuck + 1 if me.bumper and not moving else 0
        return (p.t - self._t0 > self.time_limit or self._blind > self.blind_limit
                or self._stuck > self.stuck_limit)


class ApproachObject(_Common):
    """Approach the nearest free object and seize it (§8.6.1)."""

    def __init__(self, robot: RobotConfig, **limits: float):
        super().__init__(**limits)
        m = robot.morphology
        self.name = "approach_object"
        self.front = m.chassis[0] / 2
        self.depth = m.gripper_length
        self.half_span = m.gripper_span / 2
        self._grasping = 0

    def start(self, p: Perception) -> None:
        self._reset(p)
        self._grasping = 0

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if me.gripper == "holding":
            return SkillStep((0.0, 0.0), True, SUCCESS)
        if self._grasping:
            self._grasping -= 1
            if me.gripper == "closed" or self._grasping == 0:  # closed on nothing
                return SkillStep((0.0, 0.0), False, FAILURE)
            return SkillStep((0.0, 0.0), True)
        obj = nearest_free_object(p)
        if self._common_failure(p, obj is not None):
            return SkillStep((0.0, 0.0), False, FAILURE)
        if obj is None:
            return SkillStep((0.0, 0.8), False)  # turn on the spot to look around
        if (self.front <= obj.x <= self.front + 0.8 * self.depth
                and abs(obj.y) < self.half_span - obj.width / 2):
            self._grasping = 5
            return SkillStep((0.0, 0.0), True)
        return SkillStep(steer_to(obj.x - self.front - 0.4 * self.depth, obj.y, gain=2.5,
                                  slow_within=0.4), False)


class ApproachBase(_Common):
    """Approach base `base_id`, delivering what the gripper holds (§8.6.1)."""

    def __init__(self, robot_id: str, base_id: str, **limits: float):
        super().__init__(**limits)
        self.name = f"approach_{base_id}"
        self.robot_id = robot_id
        self.base_id = base_id
        self._carrying = False

    def start(self, p: Perception) -> None:
        self._reset(p)
        self._carrying = p.self_state.gripper == "holding"

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if any(e.kind == "delivered" and e.robot == self.robot_id and e.base == self.base_id
               for e in p.events):
            return SkillStep((0.0, 0.0), False, SUCCESS)
        if self._carrying and me.gripper != "holding":
            return SkillStep((0.0, 0.0), False, FAILURE)  # lost it (or delivered elsewhere)
        base = next((b for b in p.bases if b.id == self.base_id), None)
        if self._common_failure(p, base is not None):
            return SkillStep((0.0, 0.0), False, FAILURE)
        if base is None:
            return SkillStep((0.2, 0.6), self._carrying)
        if not self._carrying and math.hypot(base.x, base.y) < base.radius:
            return SkillStep((0.0, 0.0), False, SUCCESS)
        return SkillStep(steer_to(base.x, base.y, gain=1.5), self._carrying)


class LiftObject(_Common):
    """Lift the held object (§8.4.3: the demonstrator's "lifting the ball"); success once the
    gripper is up, failure if nothing is held. With `lift_object` a learning robot has it."""

    def __init__(self, **limits: float):
        super().__init__(**limits)
        self.name = "lift_object"

    def start(self, p: Perception) -> None:
        self._reset(p)

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if me.gripper != "holding":
            return SkillStep((0.0, 0.0), False, FAILURE)
        if me.lifted:
            return SkillStep((0.0, 0.0), True, SUCCESS, lift=True)
        if p.t - self._t0 > self.time_limit:
            return SkillStep((0.0, 0.0), True, FAILURE)
        return SkillStep((0.0, 0.0), True, lift=True)


def manual_skills(robot: RobotConfig, base_ids: list[str]) -> list:
    """The action set of §8.6.1: approach the nearest object, then one skill per base (and, with
    `lift_object`, lifting the held object)."""
    lift = [LiftObject()] if robot.lift_object else []
    return [ApproachObject(robot), *(ApproachBase(robot.id, b) for b in base_ids), *lift]
