"""Messages exchanged on the bus (DESIGN.md, "Messages").

Plain frozen dataclasses, no I/O. The wire format and its validation live in
`swarm.bus.codec`; the world and the robots only ever see these objects.

Frames: every position in a `Perception` is robot-centric (x forward, y to the left, z up,
metres; yaw in radians, counter-clockwise, relative to the robot's heading), as real sensors
give them (§8.3). The robot turns them into features (distance, angle) itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

GRIPPER_STATES = ("open", "closed", "holding")
"""Gripper states a robot perceives of itself."""

EVENT_KINDS = (
    "start",  # world started (tick 0)
    "delivered",  # object entered a base; robot = last pusher/holder
    "respawned",  # object placed at a new free spot after delivery
    "picked",  # robot's gripper closed on an object
    "dropped",  # robot's gripper released an object (or lost it)
    "late",  # robot missed the lockstep deadline; its last command was kept
    "robot_lost",  # robot's liveliness token disappeared; its body is frozen
    "robot_joined",  # robot came (back) alive
    "robot_gone",  # the world stopped waiting for a lost robot (lockstep, world.rejoin_timeout)
    "restart",  # supervisor restarted a robot process
    "world_resumed",  # a restarted world went on from its last snapshot; detail: the gap
    "hung",  # supervisor killed a robot that stayed late past its hang_limit (then "restart")
    "end",  # world finished; detail holds its counters
)
"""Kinds of `WorldEvent`."""


@dataclass(frozen=True, slots=True)
class SelfState:
    """What a robot senses of its own body."""

    v: float
    """Forward speed, m/s."""
    w: float
    """Yaw rate, rad/s (counter-clockwise positive)."""
    gripper: str
    """One of GRIPPER_STATES."""
    lifted: bool
    """Whether the gripper is in its raised position."""
    bumper: bool
    """Whether the chassis touches anything but the floor."""
    holding: int = -1
    """Id of the object held in the gripper, -1 if none."""


@dataclass(frozen=True, slots=True)
class SeenObject:
    """An object within sensor range and field of view; the robot knows its properties (§9.7.1.1)."""

    id: int
    shape: str
    width: float
    height: float
    mass: float
    friction: float
    x: float
    y: float
    z: float
    yaw: float


@dataclass(frozen=True, slots=True)
class SeenBase:
    """A goal base: robot-centric position of its centre and its radius."""

    id: str
    x: float
    y: float
    radius: float


@dataclass(frozen=True, slots=True)
class SeenRobot:
    """Another robot in view: robot-centric pose, the LED (well-being) value it shows (§8.2) and
    its gripper's visible state."""

    id: str
    x: float
    y: float
    z: float
    yaw: float
    led: float
    gripper: str = "open"
    """Its gripper's state, one of GRIPPER_STATES: the jaws are visible, open, closed on nothing
    or closed on an object (§9.7.1.2's validity checks read it)."""
    lifted: bool = False
    """Whether its gripper is raised (visible, as `closed`)."""


@dataclass(frozen=True, slots=True)
class WorldEvent:
    """Something that happened in the world. `wall` is the only wall-clock field."""

    kind: str
    tick: int
    t: float
    robot: str = ""
    object: int = -1
    base: str = ""
    wall: float = 0.0
    detail: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Perception:
    """Raw perception I of one robot at one tick (world → robot)."""

    tick: int
    t: float
    self_state: SelfState
    objects: tuple[SeenObject, ...] = ()
    bases: tuple[SeenBase, ...] = ()
    robots: tuple[SeenRobot, ...] = ()
    events: tuple[WorldEvent, ...] = ()


@dataclass(frozen=True, slots=True)
class Command:
    """Motor command M(t) of one robot for one tick (robot → world).

    `motor` is in [-1, 1]^2: forward speed and turn rate, scaled in the world by the robot's own
    motor limits. `grip` closes the gripper, `lift` raises it; `led` is the well-being shown.
    `done`: the robot has finished what it came to do — an explorer has tried every object it can
    reach (swarm/robot/explorer.py); the world's `--until-explored` stop rule reads it. It is in
    the command, not the status, so that a lockstep run ends on the same tick every time.
    """

    tick: int
    motor: tuple[float, float] = (0.0, 0.0)
    grip: bool = False
    lift: bool = False
    led: float = 0.0
    done: bool = False


@dataclass(frozen=True, slots=True)
class RobotStatus:
    """Telemetry of one robot (robot → monitors); never read by other robots."""

    id: str
    tick: int
    t: float
    controller: str
    state: str
    deliveries: int
    led: float
    dropped: int = 0
    restarts: int = 0
    extra: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Recognition:
    """An imitating robot's newest recognition of a demonstrator (robot → monitors; §8.4, the
    timeline `swarm imitation` draws): over [t_start, t_end] of the observed behaviour, each
    stretch (from, to, skill) the imitator explained by one of its own skills ("" = not
    understood), and how many interactions it imported from it (Fig. 8.9)."""

    robot: str
    t: float
    demonstrator: str
    t_start: float
    t_end: float
    timeline: tuple[tuple[float, float, str], ...] = ()
    imported: int = 0


@dataclass(frozen=True, slots=True)
class TruthRobot:
    id: str
    x: float
    y: float
    yaw: float
    led: float


@dataclass(frozen=True, slots=True)
class TruthObject:
    id: int
    x: float
    y: float
    z: float


@dataclass(frozen=True, slots=True)
class Truth:
    """Ground-truth poses in the world frame (world → monitors). Robots must never read it."""

    tick: int
    t: float
    robots: tuple[TruthRobot, ...] = ()
    objects: tuple[TruthObject, ...] = ()
