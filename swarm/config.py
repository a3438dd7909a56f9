"""Scenario configuration: frozen dataclasses loaded from TOML and validated in one place.

A scenario file has `[scenario]`, `[world]` (arena, physics, clock, `[[world.bases]]`,
`[[world.objects]]`), `[[robots]]` (one entry per robot, or a group with `count`) and `[bus]`.
Unknown keys are errors; every bad value fails at load with a message naming the key, the value
and what is allowed. Defaults follow the thesis: Pioneer2DX-like robots (§7), the parameter
intervals of Tab. 9.2 (robots) and Tab. 9.3 (objects).
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarm.affordance.config import AffordanceConfig
from swarm.errors import ConfigError
from swarm.imitation.config import ImitationConfig
from swarm.motivation.config import MotivationConfig, check_drive
from swarm.params import Params, build, param
from swarm.skill.config import SkillConfig
from swarm.strategy.config import StrategyConfig


@dataclass(frozen=True)
class ArenaConfig(Params, key="world.arena"):
    """Rectangular arena centred on the origin, enclosed by walls."""

    size: tuple[float, float] = param((8.0, 8.0))
    """Inner width (x) and depth (y) in metres."""
    wall_height: float = param(0.3, lo=0.05, hi=5.0)
    """Height of the walls in metres."""
    floor_friction: float = param(0.8, lo=0.0, hi=2.0)
    """Lateral friction coefficient of the floor."""


@dataclass(frozen=True)
class BaseConfig(Params, key="world.bases"):
    """A goal base: a flat coloured disc; an object whose centre enters it is delivered."""

    id: str
    """Name of the base, e.g. "yellow"."""
    position: tuple[float, float]
    """Centre (x, y) in the world frame, metres."""
    radius: float = param(0.5, lo=0.05, hi=10.0)
    """Radius in metres."""
    colour: tuple[float, float, float] = param((1.0, 1.0, 0.0))
    """RGB colour in [0, 1]."""
    value: float = param(100.0)
    """Reward for delivering an object here (§7.1: 100; §8.6.1: 20 / 20 / 10,000)."""
    height: float = param(0.0, lo=0.0, hi=0.5)
    """A raised platform (§8.4.3, Fig. 8.6): an object counts as delivered only if it enters the
    disc with its bottom at least this high, i.e. carried in lifted. Drawn, not solid, like the
    flat bases: our robots lift by 8 cm and could not climb a solid step to put it down."""


@dataclass(frozen=True)
class ObjectConfig(Params, key="world.objects"):
    """One object (or `count` identical ones) to be delivered; Tab. 9.3 gives the intervals."""

    shape: str = param("cylinder", choices=("cube", "cylinder", "sphere"))
    """Collision shape."""
    width: float = param(0.12, lo=0.02, hi=1.0)
    """Side (cube) or diameter (cylinder, sphere) in metres."""
    height: float = param(0.18, lo=0.02, hi=1.0)
    """Height in metres (ignored for spheres)."""
    mass: float = param(1.0, lo=0.01, hi=100.0)
    """Mass in kg."""
    friction: float = param(0.6, lo=0.0, hi=2.0)
    """Lateral friction coefficient of the object's surface."""
    position: tuple[float, float] | None = param(None)
    """Start (x, y); a random free place when absent."""
    region: tuple[tuple[float, float], tuple[float, float]] | None = param(None)
    """Corners ((x0, y0), (x1, y1)) of the area where the object is placed at random and
    respawned after a delivery; the whole arena when absent."""
    count: int = param(1, lo=1, hi=1000)
    """How many such objects."""


@dataclass(frozen=True)
class WorldConfig(Params, key="world"):
    """The arena, its physics and its clock (DESIGN.md, "Time")."""

    arena: ArenaConfig = param(factory=ArenaConfig)
    """Arena geometry."""
    bases: tuple[BaseConfig, ...] = param(())
    """Goal bases."""
    objects: tuple[ObjectConfig, ...] = param(())
    """Objects to deliver."""
    physics_hz: float = param(120.0, lo=60.0, hi=2000.0)
    """Physics substep rate in Hz (120: the push tests of tests/world hold; 240 until issue 18)."""
    control_period: float = param(0.1, lo=0.005, hi=2.0)
    """Simulated seconds between two perceptions (one tick)."""
    solver_iterations: int = param(10, lo=1, hi=200)
    """PyBullet constraint solver iterations per substep (see README, "Physics choices")."""
    clock: str = param("lockstep", choices=("lockstep", "realtime"))
    """lockstep: wait for every live robot's command each tick; realtime: wall-clock pace."""
    lockstep_deadline: float = param(5.0, lo=0.01, hi=600.0)
    """Wall seconds the world waits for a robot's command before it records `late`."""
    start_timeout: float = param(60.0, lo=0.5, hi=3600.0)
    """Wall seconds the world waits at start for every configured robot to be alive."""
    rejoin_timeout: float = param(30.0, lo=0.0, hi=3600.0)
    """Lockstep: wall seconds the clock stands still for a lost robot with restart = "always"."""
    respawn: bool = param(True)
    """Whether a delivered object reappears at a random free place."""
    deliveries: str = param("touched", choices=("touched", "carried"))
    """Which objects entering a base count as delivered, and to whom. "touched" (default): every
    one, credited to the robot holding it, else to the last robot that touched it (a push, as
    in §7.3's task: push the object to the base). "carried": only an object a robot's gripper
    holds as it enters (§8.6: objects "have to be transported" to the bases); one pushed in is
    put back at a free place as a delivered one would be (event "respawned", detail pushed = 1,
    no reward to anyone), or stays where it lies when `respawn` is off. Why: with "touched", in
    ch8_three_bases (alone, 7 seeds of 20) 10 % of the deliveries were pushes: a robot driving
    to a base empty-handed shoved a lying object in and its skill got the base's reward (147
    times 10,000 at black), so that an empty-handed approach to black paid, and one push into
    black during "approach yellow" kept a robot's holding region on yellow for 20 deliveries
    (seed 2, robot r4: Q(yellow) 70 above Q(black) 56, black tried once there)."""
    object_wall_clearance: float | None = param(None, lo=0.0, hi=100.0)
    """Least distance (m) from a randomly placed object's centre (at the start or respawned) to
    each wall. None: the largest robot's footprint radius plus the placement margin, so that any
    robot of the fleet has room to take the object from every side (the thesis is silent: its
    objects are "dispersed in the environment", §7; an object 5 cm from a wall cannot be taken
    with a gripper and ended ch7 runs at 13 pushes). 0: only the object's own radius and margin."""
    wall_reset_seconds: float | None = param(None, lo=0.1, hi=1e9)
    """An object not held that has lain this many simulated seconds with its centre within
    object_wall_clearance of a wall is put at a new free place (event "respawned", detail
    from_wall = 1), as an experimenter would put it back; None: never. The thesis is silent. A
    robot that can only push (§7.3's learned skills steer speed and turn rate, no gripper)
    cannot get an object off a wall: in ch7 seed 1 the learned robot pushed it to the east wall
    after 2,450 s and slid it along the wall for the remaining 1,550 s of the run."""
    truth_every: int = param(10, lo=1, hi=100000)
    """Publish world/truth every this many ticks."""
    snapshot_every: int = param(100, lo=1, hi=10_000_000)
    """Write the world's state (`world_state.json` in the run directory) every this many ticks,
    so that a world process that dies can be restarted from it."""
    restart_limit: int = param(3, lo=0, hi=1000)
    """Most restarts of the world process in one run (from its last snapshot)."""


LIFT_HEIGHT = 0.08
"""How far a raised gripper lifts a held object, metres (the world's lift; robots know their own)."""


@dataclass(frozen=True)
class MorphologyConfig(Params, key="robots.morphology"):
    """Physical parameters of a robot body (Tab. 9.2); heterogeneity comes from these."""

    motor_power: float = param(3.0, lo=0.05, hi=50.0)
    """Heaviest mass (kg) the robot can push on the floor: sets the wheels' force limit."""
    motor_speed: float = param(0.2, lo=0.01, hi=2.0)
    """Top forward speed in m/s (Tab. 9.2: 0.03 to 0.2)."""
    turn_speed: float = param(1.5, lo=0.05, hi=10.0)
    """Top yaw rate in rad/s."""
    gripper_length: float = param(0.12, lo=0.02, hi=0.5)
    """Depth of the gripper's jaws in metres (Tab. 9.2: 0.08 to 0.2)."""
    gripper_span: float = param(0.3, lo=0.05, hi=1.0)
    """Opening between the jaws in metres; wider objects cannot be seized (Tab. 9.2: 0.16 to 0.5)."""
    closing_force: float = param(10.0, lo=0.1, hi=200.0)
    """Closing force in kg-force: limits what the closed gripper can hold and pull."""
    lifting_force: float = param(40.0, lo=0.1, hi=500.0)
    """Lifting force in kg-force (Tab. 9.2: 30 to 80)."""
    form: str = param("normal", choices=("normal", "barb"))
    """Shape of the jaws (Fig. 9.11)."""
    chassis: tuple[float, float, float] = param((0.44, 0.38, 0.22))
    """Chassis length, width, height in metres (Pioneer2DX-like)."""
    rear: str = param("square", choices=("square", "round"))
    """The chassis' back seen from above: "square" (the box) or "round" (a cylinder of the
    chassis' width about the wheel axle, as the Pioneer2DX's rounded back; see world/body.py
    for its bulge into the mouth). A box flush along a
    wall cannot turn at all, its rear corner would swing into the wall, and only slides along it
    (measured: tests/world/test_body.py); a round back turns away from the wall."""
    mass: float = param(9.0, lo=0.5, hi=200.0)
    """Mass of the chassis in kg."""


@dataclass(frozen=True)
class SensorConfig(Params, key="robots.sensor"):
    """Range and field of view of the robot's perception of objects, bases and robots."""

    range: float = param(8.0, lo=0.1, hi=1000.0)
    """Sensor range in metres."""
    fov: float = param(360.0, lo=1.0, hi=360.0)
    """Field of view in degrees, centred on the heading (§9.7.1.1: two lasers give 360)."""
    memory: bool = param(False)
    """Keep the bases seen, dead-reckoned by the robot's own motion, while they are out of view
    (ours; the thesis is silent; swarm/robot/memory.py). False: only what is in view."""


@dataclass(frozen=True)
class RobotConfig(Params, key="robots"):
    """One robot; with `count` > 1 a group whose ids are `{id}{1..count}`."""

    id: str
    """Robot id (letters, digits, '_' and '-'), or the id prefix of a group."""
    position: tuple[float, float] | None = param(None)
    """Start (x, y) in metres; a random free place when absent."""
    yaw: float | None = param(None)
    """Start heading in degrees; random when absent."""
    region: tuple[tuple[float, float], tuple[float, float]] | None = param(None)
    """Corners ((x0, y0), (x1, y1)) of the area where a robot without `position` starts at a
    random free place; the whole arena when absent."""
    count: int = param(1, lo=1, hi=1000)
    """Number of robots in this group."""
    controller: str = param("scripted", choices=("scripted", "learning", "observer", "explorer"))
    """What turns perceptions into commands: hand-written skills, or the motivation and
    strategy layers learning (§7.4) over the skills named by `skills`; "observer" is a learning
    robot that stands still and only watches and imitates (the fixed imitator of §8.4.3);
    "explorer" tests the affordances of every object it sees (§9.7, swarm/robot/explorer.py)."""
    skills: str = param("scripted", choices=("scripted", "learned"))
    """Learning controller's action set: the hand-made skills ("manual", §7.4) or skills the
    skill layer learns by motor babbling ("learned", §6, §7.3: the fully autonomous robot)."""
    target_base: str = param("nearest")
    """Scripted controller: base id to deliver to, "nearest" or "best" (highest value)."""
    avoid_robots: bool = param(True)
    """Hand-made skills (scripted controller and the learning controller's "scripted" skills):
    pass robots standing in the way (keep right, `swarm.robot.scripted.detour`); false: drive
    straight at the target (the earlier skills). The thesis is silent on how its predefined
    skills steer (§8.6.1)."""
    lift_object: bool = param(False)
    """Scripted controller: lift a seized object before carrying it (the demonstrator of §8.4.3);
    learning controller with hand-made skills: one more skill, lifting the held object."""
    explore_rounds: int = param(1, lo=0, hi=1000)
    """Explorer: how many times it runs the exploration sequence on each object it sees; 0 = it
    only watches (and still records the affordances of the robots it sees)."""
    morphology: MorphologyConfig = param(factory=MorphologyConfig)
    """Body parameters."""
    sensor: SensorConfig = param(factory=SensorConfig)
    """Perception parameters."""
    strategy: StrategyConfig = param(factory=StrategyConfig)
    """Parameters of the strategy layer (§5; defaults from §7.2), for controller = "learning"."""
    skill: SkillConfig = param(factory=SkillConfig)
    """Parameters of the skill layer (§6; defaults from §7.3), for skills = "learned"."""
    unseen_target: str = param("unavailable", choices=("unavailable", "record"))
    """Learning controller with hand-made skills: whether it may choose to approach a base it
    has never perceived. "unavailable" (ours): not while it knows another base; such an
    approach can only circle looking and give up (`why = "blind"`), a failed precondition of
    the skill, not a test of it from that state (cf. "⊥" of Valid_j, §9.2), and with the base
    memory its recorded failure went stale once the base was found (swarm/robot/learning.py).
    "record": every skill may be chosen at any time, and every blind failure is experience
    (§5 as printed)."""
    held_observation: str = param("seen", choices=("seen", "zero"))
    """Learning controller, push drive (Eq. 7.3's I_s = (d_g, alpha_g, d_q, alpha_q)): where a
    held object is in the observation. "seen" (the thesis' reading): at the distance it is
    seen, which in our jaws is 0.323-0.348 m, the distance at which a free object in front of
    them is taken (0.322-0.35 m; measured on ctf1, learned skills, seed 17), so no region can
    tell holding from not and the holding states' greedy actions were taken empty-handed (and
    the other way round). "zero" (ours, as §8.6's observation has it): at d_q = 0."""
    imitation: bool = param(False)
    """Whether the robot watches the others and imports what it understands of their rewarded
    behaviour into its strategy (§8), for controller = "learning"."""
    imitator: ImitationConfig = param(factory=ImitationConfig)
    """Parameters of imitation (§8), for imitation = true."""
    demonstrator: str = param("any", choices=("any", "affordance", "random"))
    """Whom an imitating robot imitates: any robot it sees (§8); the one nearest to it in
    affordance networks (§9, Eq. 9.31), learned from what it saw the robots do with objects; or
    one drawn at random at every attempt (§9.7.3's reference)."""
    affordance: AffordanceConfig = param(factory=AffordanceConfig)
    """Parameters of the affordance choice (§9), for demonstrator = "affordance"."""
    restart: str = param("always", choices=("always", "never"))
    """Whether the supervisor restarts this robot's process when it dies."""
    restart_limit: int = param(5, lo=0, hi=1000)
    """Most restarts per robot in one run."""
    hang_limit: float = param(30.0, lo=0.5, hi=86400.0)
    """Wall seconds a robot may stay late (the world waiting on its command) without sending a
    status before the supervisor takes it as hung, kills it and restarts it per `restart`."""
    status_period: float = param(1.0, lo=0.05, hi=60.0)
    """Simulated seconds between two status messages."""
    checkpoint_period: float = param(10.0, lo=0.1, hi=3600.0)
    """Simulated seconds between two checkpoints of the robot's knowledge (and at shutdown)."""


@dataclass(frozen=True)
class SecurityConfig(Params, key="bus.security"):
    """Secure mode (`[bus.security]`, or `swarm up --secure`; swarm/bus/security.py): per-process
    credentials, user/password authentication of every session and a default-deny access-control
    list at the router; TLS links when the certificate paths are given."""

    enabled: bool = param(False)
    tls_certificate: str | None = param(None)
    """Router certificate (PEM); with `tls_private_key`, the router listens on tls/ instead of tcp/."""
    tls_private_key: str | None = param(None)
    tls_root_ca: str | None = param(None)
    """CA certificate (PEM) the clients check the router's certificate against."""


@dataclass(frozen=True)
class BusConfig(Params, key="bus"):
    """Zenoh session settings shared by every process of the fleet."""

    fleet: str = param("default")
    """Fleet name: all keys live under swarm/{fleet}/."""
    listen: tuple[str, ...] = param(())
    """Endpoints the router listens on; empty: a free port on 127.0.0.1."""
    connect: tuple[str, ...] = param(())
    """Endpoints clients connect to; empty: the supervisor's router."""
    multicast_scouting: bool = param(False)
    """Zenoh multicast scouting (off: no surprise peers)."""
    zenoh_config: str | None = param(None)
    """Optional path to a standard Zenoh json5 config applied first."""
    security: SecurityConfig = param(factory=SecurityConfig)
    """Authentication and access control (off by default)."""


@dataclass(frozen=True)
class ScenarioMeta(Params, key="scenario"):
    """Name and seed of the scenario."""

    name: str = param("scenario")
    """Human-readable name."""
    seed: int = param(0, lo=0)
    """Root seed; fans out to the world and every robot via numpy SeedSequence."""
    thesis: str = param("")
    """Thesis section this scenario reproduces."""


@dataclass(frozen=True)
class Scenario(Params, key=""):
    """A whole scenario file."""

    scenario: ScenarioMeta = param(factory=ScenarioMeta)
    world: WorldConfig = param(factory=WorldConfig)
    robots: tuple[RobotConfig, ...] = param(())
    motivation: MotivationConfig = param(factory=MotivationConfig)
    """The drives every robot has (§4; the thesis' robots share one overall goal)."""
    bus: BusConfig = param(factory=BusConfig)

    def robot(self, robot_id: str) -> RobotConfig:
        """The robot with this id; ConfigError naming the known ids otherwise."""
        for r in self.robots:
            if r.id == robot_id:
                return r
        known = ", ".join(r.id for r in self.robots)
        raise ConfigError(f"unknown robot id {robot_id!r}; this scenario has: {known}")

    @property
    def robot_ids(self) -> tuple[str, ...]:
        return tuple(r.id for r in self.robots)


# ---------------------------------------------------------------- loading and validation


def _expand_groups(robots: tuple[RobotConfig, ...]) -> tuple[RobotConfig, ...]:
    out: list[RobotConfig] = []
    for r in robots:
        if r.count == 1:
            out.append(r)
            continue
        if r.position is not None:
            raise ConfigError(f"robots.{r.id}: a group (count = {r.count}) cannot have one position")
        out.extend(dataclasses.replace(r, id=f"{r.id}{i}", count=1) for i in range(1, r.count + 1))
    return tuple(out)


def _check(sc: Scenario) -> None:
    import re

    if not sc.robots:
        raise ConfigError("robots: at least one [[robots]] entry is required")
    if sc.bus.zenoh_config is not None and not Path(sc.bus.zenoh_config).is_file():
        raise ConfigError(f"bus.zenoh_config: file not found: {sc.bus.zenoh_config}")
    sec = sc.bus.security
    for name in ("tls_certificate", "tls_private_key", "tls_root_ca"):
        path = getattr(sec, name)
        if path is not None and not Path(path).is_file():
            raise ConfigError(f"bus.security.{name}: file not found: {path}")
    if (sec.tls_certificate is None) != (sec.tls_private_key is None) or (
            sec.tls_certificate is not None and sec.tls_root_ca is None):
        raise ConfigError("bus.security: TLS needs tls_certificate, tls_private_key and tls_root_ca together")
    if sec.enabled and sc.bus.zenoh_config is not None:
        raise ConfigError("bus.security: secure mode writes its own zenoh configs; drop bus.zenoh_config")
    ids = [r.id for r in sc.robots]
    for rid in ids:
        if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", rid):
            raise ConfigError(f"robots.id: {rid!r} is not allowed; use letters, digits, _ and -")
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise ConfigError(f"robots.id: duplicate id {sorted(dup)[0]!r}")
    base_ids = [b.id for b in sc.world.bases]
    if len(set(base_ids)) != len(base_ids):
        raise ConfigError("world.bases.id: base ids must be unique")
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", sc.bus.fleet):
        raise ConfigError(f"bus.fleet: {sc.bus.fleet!r} is not allowed; use letters, digits, _ and -")
    check_drive(sc.motivation, {b.id: b.value for b in sc.world.bases})  # e.g. goal_base
    allowed = ("nearest", "best", *base_ids)
    for r in sc.robots:
        if r.target_base not in allowed:
            raise ConfigError(
                f"robots.{r.id}.target_base: {r.target_base!r} is not allowed; "
                f"use one of {' | '.join(allowed)}")
    for r in sc.robots:
        if r.imitation and r.controller in ("scripted", "explorer"):
            raise ConfigError(f"robots.{r.id}.imitation: true needs controller = \"learning\" or "
                              f"\"observer\" (a {r.controller} robot has no strategy to learn from it)")
        if r.demonstrator != "any" and not r.imitation:
            raise ConfigError(f"robots.{r.id}.demonstrator: {r.demonstrator!r} needs imitation = true "
                              "(whom to imitate matters only to a robot that imitates)")
        if r.controller == "observer" and r.skills == "learned":
            raise ConfigError(f"robots.{r.id}.skills: \"learned\" is not allowed with controller = "
                              "\"observer\" (an observer never moves, so it cannot babble); use \"scripted\"")
    sx, sy = sc.world.arena.size
    if not (0.5 <= sx <= 200 and 0.5 <= sy <= 200):
        raise ConfigError(f"world.arena.size: {sc.world.arena.size!r} is out of range; "
                          "allowed 0.5 to 200 m per side")
    for b in sc.world.bases:
        if abs(b.position[0]) > sx / 2 or abs(b.position[1]) > sy / 2:
            raise ConfigError(f"world.bases.{b.id}.position: {b.position!r} is outside the arena")
        if not all(0.0 <= c <= 1.0 for c in b.colour):
            raise ConfigError(f"world.bases.{b.id}.colour: {b.colour!r} is out of range; "
                              "give three values in [0, 1]")
    regions = [(f"world.objects[{i}].region", o.region) for i, o in enumerate(sc.world.objects)]
    regions += [(f"robots.{r.id}.region", r.region) for r in sc.robots]
    for where, region in regions:
        if region is not None:
            (x0, y0), (x1, y1) = region
            if not (x0 < x1 and y0 < y1):
                raise ConfigError(f"{where}: {region!r} needs x0 < x1 and y0 < y1")
            if x0 < -sx / 2 or x1 > sx / 2 or y0 < -sy / 2 or y1 > sy / 2:
                raise ConfigError(f"{where}: {region!r} is outside the arena")
    for i, o in enumerate(sc.world.objects):
        if o.position is not None and (abs(o.position[0]) >= sx / 2 - o.width / 2
                                       or abs(o.position[1]) >= sy / 2 - o.width / 2):
            raise ConfigError(f"world.objects[{i}].position: {o.position!r} is outside the arena")
    # (low, high) per chassis dimension; the wheels (radius 0.08 m) sit inside the width
    limits = (("length", 0.15, 2.0), ("width", 0.25, 2.0), ("height", 0.05, 1.0))
    for r in sc.robots:
        m = r.morphology
        for value, (name, lo, hi) in zip(m.chassis, limits):
            if not lo <= value <= hi:
                raise ConfigError(f"robots.{r.id}.morphology.chassis: {name} {value!r} is out of "
                                  f"range; allowed [{lo}, {hi}] m")
        footprint = max(m.chassis[0] + m.gripper_length, m.chassis[1], m.gripper_span)
        if footprint > min(sx, sy) / 2:
            raise ConfigError(f"robots.{r.id}.morphology: a robot {footprint:.2f} m long does not "
                              f"fit an arena of {sx:g} x {sy:g} m; make world.arena.size larger")
        if r.position is not None and (abs(r.position[0]) >= sx / 2 - footprint / 2
                                       or abs(r.position[1]) >= sy / 2 - footprint / 2):
            raise ConfigError(f"robots.{r.id}.position: {r.position!r} is outside the arena")


def from_dict(data: dict, source: str = "<dict>") -> Scenario:
    """Build and validate a Scenario from a parsed TOML table."""
    try:
        sc = build(Scenario, data, "")
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    sc = dataclasses.replace(sc, robots=_expand_groups(sc.robots))
    try:
        _check(sc)
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    return sc


def load(path: str | Path, overrides: dict | None = None) -> Scenario:
    """Load a scenario TOML file, with optional nested overrides (e.g. {"scenario": {"seed": 3}})."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {p}") from None
    except IsADirectoryError:
        raise ConfigError(f"{p} is a directory; give a scenario .toml file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a UTF-8 text file") from None
    except OSError as e:
        raise ConfigError(f"cannot read {p}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML: {e}") from None
    if overrides:
        data = merge(data, overrides)
    return from_dict(data, str(p))


def merge(base: dict, over: dict) -> dict:
    """Recursively merge `over` into a copy of `base` (tables merge, other values replace)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def to_dict(obj: Any) -> Any:
    """The inverse of loading: plain TOML-able data (None values left out)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if getattr(obj, f.name) is not None}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


def dumps_toml(data: dict) -> str:
    """Plain data (from `to_dict`) as TOML text (tomli_w); `load` reads it back to the same data."""
    import tomli_w

    return tomli_w.dumps(data)
