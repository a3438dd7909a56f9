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

Giving up: the thesis' learned skills fail when their error stops falling (the abort threshold
C_a of §6.2.3); a hand-made skill likewise fails when it has not come `progress` (5 cm) closer
to its target than before for `stall_seconds` (20 s), and, as a backstop, after `time_limit`
(180 s). A fixed 60-s limit (the earlier rule, `stall_seconds = None, time_limit = 60`) cut
carries that were still closing in: ctf3 with six learners, seeds 1 and 8, 3,000 s: 17 of 197
carries to the far black base ended as 60-s time-outs still holding the object, while 11
successful ones took 50-59 s; those failures raised the carry's failure rate f and with it the
exploration of P_f (Fig. 5.4) in the very regions where it was greedy.

The steering reuses the scripted controller's functions, so the "manual skills" condition and
the scripted robots behave alike; both pass robots in their path (`scripted.detour`). §8.6.1
names the skills and says nothing of how they steer: passing others is our choice, measured
above, and `avoid_robots = false` keeps skills that drive straight at their target. Pure: no
I/O, no clock (time is `Perception.t`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from swarm.config import RobotConfig
from swarm.protocol import Perception
from swarm.robot.scripted import BACKOFF_TICKS, detour, nearest_free_object, steer_to

RUNNING, SUCCESS, FAILURE = "running", "success", "failure"


@dataclass(frozen=True)
class SkillStep:
    """One tick of a skill: the motor vector, the gripper, and whether the skill ended."""

    motor: tuple[float, float]
    grip: bool
    status: str = RUNNING
    lift: bool = False
    why: str = ""
    """Why a skill failed (for traces): "time", "blind", "stuck", "stalled", "lost",
    "not applicable" or "grasp"; empty otherwise."""


@dataclass
class _Common:
    """What every manual skill tracks: its start time, blind and stuck counters."""

    time_limit: float = 180.0
    """Simulated seconds after which the skill gives up (failure) however it goes: a backstop."""
    stall_seconds: float | None = 20.0
    """Seconds without coming `progress` metres closer to its target than it has been before
    after which the skill gives up (failure); None: only the time limit."""
    progress: float = 0.05
    """Metres closer to the target that count as progress."""
    blind_limit: int = 60
    """Ticks without seeing its target before it gives up."""
    stuck_limit: int = 40
    """Ticks of bumper contact without motion before it backs off (or gives up)."""
    backoffs: int = 2
    """Times it backs off when stuck (reverse, then turn, as the scripted robots do) before a
    further stuck gives up; 0: give up at the first (the earlier skills). Two robots that drive
    into each other stay pinned until one backs off: measured on ctf3 with six learners, carries
    that ended in a stuck failure while the robot still held its object, one after another."""

    def _reset(self, p: Perception) -> None:
        self._t0 = p.t
        self._blind = 0
        self._stuck = 0
        self._backing = 0
        self._backed = 0
        self._turn = 1.0
        self._best = math.inf
        self._since = p.t

    def _stalled(self, p: Perception, distance: float | None) -> bool:
        """No progress towards the target (at `distance`, None if unseen) for stall_seconds."""
        if distance is not None and distance < self._best - self.progress:
            self._best, self._since = distance, p.t
        return self.stall_seconds is not None and p.t - self._since > self.stall_seconds

    def _common_failure(self, p: Perception, seen: bool, distance: float | None = None) -> str:
        """The reason the skill gives up now ("time", "blind", "stuck", "stalled"), or ""."""
        me = p.self_state
        self._blind = 0 if seen else self._blind + 1
        moving = abs(me.v) > 0.02 or abs(me.w) > 0.1
        backing = self._backing > 0
        self._stuck = self._stuck + 1 if me.bumper and not moving and not backing else 0
        if self._stuck > self.stuck_limit and self._backed < self.backoffs:
            self._stuck = 0
            self._backed += 1
            self._backing = 2 * BACKOFF_TICKS
            self._turn = -self._turn if self._backed > 1 else (1.0 if p.tick % 2 else -1.0)
        stalled = self._stalled(p, distance)
        for why, now in (("time", p.t - self._t0 > self.time_limit),
                         ("blind", self._blind > self.blind_limit),
                         ("stuck", self._stuck > self.stuck_limit), ("stalled", stalled)):
            if now:
                return why
        return ""

    def _backoff(self, grip: bool) -> SkillStep | None:
        """While backing off: reverse, then turn on the spot (holding what is held)."""
        if self._backing <= 0:
            return None
        self._backing -= 1
        motor = (-0.6, 0.0) if self._backing >= BACKOFF_TICKS else (0.0, self._turn)
        return SkillStep(motor, grip)


class ApproachObject(_Common):
    """Approach the nearest free object and seize it (§8.6.1)."""

    def __init__(self, robot: RobotConfig, **limits: float):
        super().__init__(**limits)
        self.avoid = robot.avoid_robots
        m = robot.morphology
        self.name = "approach_object"
        self.front = m.chassis[0] / 2
        self.depth = m.gripper_length
        self.half_span = m.gripper_span / 2
        self._grasping = 0
        self.holding_succeeds = False
        """True: the skill succeeds at once when an object is already held (the earlier reading)."""

    def start(self, p: Perception) -> None:
        self._reset(p)
        self._grasping = 0

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if me.gripper == "holding":
            # Seized: success. Holding already when it starts, another object cannot be seized:
            # the skill does not apply, so it fails (keeping the held one). As a success it was
            # a 0.1-s self-loop that in a region mixing holding and not holding looked as good
            # as the region itself; as a failure its failure rate there tells the failure
            # heuristic (Eq. 5.27) where it applies (tests/strategy/test_carry.py).
            started_holding = p.t == self._t0 and not self.holding_succeeds
            return (SkillStep((0.0, 0.0), True, FAILURE, why="not applicable") if started_holding
                    else SkillStep((0.0, 0.0), True, SUCCESS))
        if self._grasping:
            self._grasping -= 1
            if me.gripper == "closed" or self._grasping == 0:  # closed on nothing
                return SkillStep((0.0, 0.0), False, FAILURE, why="grasp")
            return SkillStep((0.0, 0.0), True)
        obj = nearest_free_object(p)
        why = self._common_failure(p, obj is not None,
                                   None if obj is None else math.hypot(obj.x, obj.y))
        if why:
            return SkillStep((0.0, 0.0), False, FAILURE, why=why)
        backing = self._backoff(False)
        if backing is not None:
            return backing
        if obj is None:
            return SkillStep((0.0, 0.8), False)  # turn on the spot to look around
        if (self.front <= obj.x <= self.front + 0.8 * self.depth
                and abs(obj.y) < self.half_span - obj.width / 2):
            self._grasping = 5
            return SkillStep((0.0, 0.0), True)
        x, y = obj.x - self.front - 0.4 * self.depth, obj.y
        if self.avoid:
            x, y = detour(p.robots, x, y)
        return SkillStep(steer_to(x, y, gain=2.5, slow_within=0.4), False)


class ApproachBase(_Common):
    """Approach base `base_id`, delivering what the gripper holds (§8.6.1)."""

    def __init__(self, robot_id: str, base_id: str, avoid: bool = True, **limits: float):
        super().__init__(**limits)
        self.avoid = avoid
        self.name = f"approach_{base_id}"
        self.robot_id = robot_id
        self.base_id = base_id
        self._carrying = False
        self.on_base_succeeds = False
        """True: empty-handed on the base at the start is a success (the earlier reading)."""

    def start(self, p: Perception) -> None:
        self._reset(p)
        self._carrying = p.self_state.gripper == "holding"

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if any(e.kind == "delivered" and e.robot == self.robot_id and e.base == self.base_id
               for e in p.events):
            return SkillStep((0.0, 0.0), False, SUCCESS)
        if self._carrying and me.gripper != "holding":
            # lost it (or delivered elsewhere)
            return SkillStep((0.0, 0.0), False, FAILURE, why="lost")
        base = next((b for b in p.bases if b.id == self.base_id), None)
        why = self._common_failure(p, base is not None,
                                   None if base is None else math.hypot(base.x, base.y))
        if why:
            return SkillStep((0.0, 0.0), False, FAILURE, why=why)
        backing = self._backoff(self._carrying)
        if backing is not None:
            return backing
        if base is None:
            return SkillStep((0.2, 0.6), self._carrying)
        if not self._carrying and math.hypot(base.x, base.y) < base.radius:
            # empty-handed on the base: done, unless it started there, where it does not apply
            # (as ApproachObject while holding): a 0.1-s success that changes nothing is a
            # self-loop the greedy policy repeats (measured: 30 in a row on yellow, ctf3)
            started_on = p.t == self._t0 and not self.on_base_succeeds
            return (SkillStep((0.0, 0.0), False, FAILURE, why="not applicable") if started_on
                    else SkillStep((0.0, 0.0), False, SUCCESS))
        x, y = detour(p.robots, base.x, base.y) if self.avoid else (base.x, base.y)
        return SkillStep(steer_to(x, y, gain=1.5), self._carrying)


class LiftObject(_Common):
    """Lift the held object (§8.4.3: the demonstrator's "lifting the ball"); success once the
    gripper is up, failure if nothing is held. With `lift_object` a learning robot has it."""

    def __init__(self, **limits: float):
        super().__init__(**{"time_limit": 60.0, **limits})  # it moves nothing: no progress to see
        self.name = "lift_object"

    def start(self, p: Perception) -> None:
        self._reset(p)

    def step(self, p: Perception) -> SkillStep:
        me = p.self_state
        if me.gripper != "holding":
            return SkillStep((0.0, 0.0), False, FAILURE, why="not applicable")
        if me.lifted:
            return SkillStep((0.0, 0.0), True, SUCCESS, lift=True)
        if p.t - self._t0 > self.time_limit:
            return SkillStep((0.0, 0.0), True, FAILURE, why="time")
        return SkillStep((0.0, 0.0), True, lift=True)


def manual_skills(robot: RobotConfig, base_ids: list[str]) -> list:
    """The action set of §8.6.1: approach the nearest object, then one skill per base (and, with
    `lift_object`, lifting the held object)."""
    lift = [LiftObject()] if robot.lift_object else []
    return [ApproachObject(robot), *(ApproachBase(robot.id, b, robot.avoid_robots) for b in base_ids),
            *lift]
