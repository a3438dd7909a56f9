"""The arena: floor, walls, goal bases and the objects to deliver (thesis §7, §8.6, §9.7.1.1).

Floor: an infinite collision plane with the configured friction (and a flat visual the size of
the arena for rendering). Walls: four static boxes whose inner faces are at ±size/2. Bases: flat
coloured discs that are purely visual (no collision shape at all), so robots and objects pass
over them; delivery is a rule on the object's centre (`world.rules`). Objects: a box, cylinder or
sphere with the configured width, height, mass and friction (Tab. 9.3).

Friction: PyBullet multiplies the two surfaces' coefficients at a contact, so an object of
friction f on a floor of friction F slides at f·F·m·g; robots see the object's own f.

Placement (`free_place`) is pure numpy and draws only from the generator it is given, so the
same seed gives the same places.

Idle objects may sleep (Bullet deactivation, deterministic): it saves about a tenth of the
physics time; contacts with awake bodies wake them, and a respawn or grasp wakes them explicitly.

Departures: spheres get a small rolling friction so they come to rest instead of rolling for
ever on the ideal plane (Gazebo/ODE in the thesis has similar damping). Objects' `height` is
ignored for spheres, whose height is their diameter.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm.config import ArenaConfig, BaseConfig, ObjectConfig, Scenario
from world.body import geometry
from world.engine import pybullet as p

log = logging.getLogger(__name__)

WALL_THICKNESS = 0.1
"""Thickness of the arena walls, metres."""
WALL_FRICTION = 0.3
"""Lateral friction of the walls: low, so robots and objects slide along rather than stick."""
PLACE_MARGIN = 0.05
"""Extra clearance (m) between a new place and walls, bases, robots and objects."""
SPHERE_ROLLING_FRICTION = 0.002
"""Rolling friction of spheres so that they come to rest."""
OBJECT_COLOURS = {
    "cube": (0.85, 0.25, 0.2, 1.0),
    "cylinder": (0.2, 0.45, 0.85, 1.0),
    "sphere": (0.95, 0.55, 0.1, 1.0),
}
"""Render colour of each object shape."""


@dataclass(frozen=True)
class ObjectBody:
    """One object in the simulation: its PyBullet body and the properties robots know of it."""

    id: int
    body: int
    shape: str
    width: float
    height: float
    mass: float
    friction: float

    @property
    def rest_z(self) -> float:
        """Height of the centre when the object rests upright on the floor."""
        return self.height / 2.0

    @property
    def footprint(self) -> float:
        """Radius of a circle around the centre that covers the object seen from above."""
        return object_footprint(self.shape, self.width)


def object_footprint(shape: str, width: float) -> float:
    """Radius of a circle covering an upright object of this shape and width from above."""
    return width / math.sqrt(2.0) if shape == "cube" else width / 2.0


def object_name(index: int, shape: str, width: float) -> str:
    """How messages name an object: "object 3 (cylinder, width 0.2 m)"."""
    return f"object {index} ({shape}, width {width:g} m)"


def expand_objects(objects: Sequence[ObjectConfig]) -> list[ObjectConfig]:
    """One entry per object, in config order (an entry with `count` N gives N objects)."""
    return [o for o in objects for _ in range(o.count)]


def build_floor_and_walls(client: int, arena: ArenaConfig) -> int:
    """Create floor and walls; returns the floor's body id (contacts with it are not bumps)."""
    sx, sy = arena.size
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[sx / 2 + WALL_THICKNESS,
                                                          sy / 2 + WALL_THICKNESS, 0.0005],
                                 visualFramePosition=[0, 0, -0.0005],
                                 rgbaColor=[0.82, 0.82, 0.8, 1.0], physicsClientId=client)
    floor = p.createMultiBody(0.0, plane, visual, [0, 0, 0], physicsClientId=client)
    p.changeDynamics(floor, -1, lateralFriction=arena.floor_friction, physicsClientId=client)
    h, t = arena.wall_height, WALL_THICKNESS
    walls = [  # (centre x, centre y, half x, half y)
        (0.0, sy / 2 + t / 2, sx / 2 + t, t / 2),
        (0.0, -sy / 2 - t / 2, sx / 2 + t, t / 2),
        (sx / 2 + t / 2, 0.0, t / 2, sy / 2 + t),
        (-sx / 2 - t / 2, 0.0, t / 2, sy / 2 + t),
    ]
    for cx, cy, hx, hy in walls:
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[hx, hy, h / 2], physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[hx, hy, h / 2],
                                  rgbaColor=[0.35, 0.35, 0.38, 1.0], physicsClientId=client)
        wall = p.createMultiBody(0.0, col, vis, [cx, cy, h / 2], physicsClientId=client)
        p.changeDynamics(wall, -1, lateralFriction=WALL_FRICTION, physicsClientId=client)
    return floor


def build_bases(client: int, bases: Sequence[BaseConfig]) -> None:
    """Coloured discs (a raised base: a cylinder of its height), visual only: nothing collides
    with a base."""
    for b in bases:
        h = max(b.height, 0.002)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=b.radius, length=h,
                                  rgbaColor=[*b.colour, 1.0], physicsClientId=client)
        p.createMultiBody(0.0, -1, vis, [b.position[0], b.position[1], h / 2],
                          physicsClientId=client)


def build_object(client: int, index: int, cfg: ObjectConfig, xy: tuple[float, float],
                 yaw: float) -> ObjectBody:
    """Create one object resting upright at `xy` with heading `yaw`."""
    w = cfg.width
    h = w if cfg.shape == "sphere" else cfg.height
    colour = OBJECT_COLOURS[cfg.shape]
    if cfg.shape == "cube":
        he = [w / 2, w / 2, h / 2]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=colour,
                                  physicsClientId=client)
    elif cfg.shape == "cylinder":
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=w / 2, height=h,
                                     physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=w / 2, length=h, rgbaColor=colour,
                                  physicsClientId=client)
    else:
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=w / 2, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=w / 2, rgbaColor=colour,
                                  physicsClientId=client)
    body = p.createMultiBody(cfg.mass, col, vis, [xy[0], xy[1], h / 2],
                             p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=client)
    # objects at rest may sleep (Bullet's deactivation): idle objects then cost no physics time
    # until something touches them; a teleport or a grasp wakes them explicitly
    dyn = {"lateralFriction": cfg.friction,
           "activationState": p.ACTIVATION_STATE_ENABLE_SLEEPING}
    if cfg.shape == "sphere":
        dyn.update(rollingFriction=SPHERE_ROLLING_FRICTION, spinningFriction=SPHERE_ROLLING_FRICTION)
    p.changeDynamics(body, -1, physicsClientId=client, **dyn)
    return ObjectBody(id=index, body=body, shape=cfg.shape, width=w, height=h, mass=cfg.mass,
                      friction=cfg.friction)


def place_object(client: int, obj: ObjectBody, xy: tuple[float, float], yaw: float) -> None:
    """Move an object (at rest, upright) to a new place."""
    p.resetBasePositionAndOrientation(obj.body, [xy[0], xy[1], obj.rest_z],
                                      p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=client)
    p.resetBaseVelocity(obj.body, [0, 0, 0], [0, 0, 0], physicsClientId=client)
    wake(client, obj)


def wake(client: int, obj: ObjectBody) -> None:
    """Wake a (possibly sleeping) object so the solver moves it again."""
    p.changeDynamics(obj.body, -1, activationState=p.ACTIVATION_STATE_WAKE_UP,
                     physicsClientId=client)


def free_place(rng: np.random.Generator, arena_size: tuple[float, float], radius: float,
               occupied: np.ndarray, bases: np.ndarray, avoid_bases: bool = True,
               max_tries: int = 5000, what: str = "a disc",
               region: tuple[tuple[float, float], tuple[float, float]] | None = None,
               wall_clearance: float = 0.0) -> tuple[float, float]:
    """A random (x, y) inside the walls where a disc of `radius` overlaps nothing.

    With `region` ((x0, y0), (x1, y1)) the centre is drawn inside that rectangle too (clipped to
    the walls), e.g. to keep objects in the part of the field the thesis puts them in (§8.6.1).
    `wall_clearance` is the least distance of the centre from each wall (at least the disc's
    radius plus PLACE_MARGIN), e.g. room for a robot to take an object from every side.

    occupied: (K, 3) discs (x, y, r) already taken by robots and objects; bases: (B, 3) discs
    (x, y, r) to keep out of when `avoid_bases` (a new object must not count as delivered).
    Draws only from `rng`. If no free place is found in `max_tries`, returns the least crowded
    candidate seen and logs a warning rather than stopping the run. Raises ValueError, naming
    `what` is being placed and the arena's size, when the disc cannot fit inside the walls at all.
    """
    from_wall = max(radius + PLACE_MARGIN, wall_clearance)
    hx = arena_size[0] / 2 - from_wall
    hy = arena_size[1] / 2 - from_wall
    if hx <= 0 or hy <= 0:
        sx, sy = arena_size
        if wall_clearance > radius + PLACE_MARGIN:
            raise ValueError(
                f"{what} does not fit an arena of {sx:g} x {sy:g} m: its centre must be at least "
                f"{from_wall:.2f} m from the walls (world.object_wall_clearance; an arena side of "
                f"at least {2 * from_wall:.2f} m); make world.arena.size larger or the clearance "
                f"smaller")
        raise ValueError(
            f"{what} does not fit an arena of {sx:g} x {sy:g} m: it needs a free disc of radius "
            f"{radius:.2f} m at least {PLACE_MARGIN:g} m from the walls (an arena side of at "
            f"least {2 * from_wall:.2f} m); make world.arena.size larger")
    x_lo, x_hi, y_lo, y_hi = -hx, hx, -hy, hy
    if region is not None:
        (x0, y0), (x1, y1) = region
        x_lo, x_hi = max(x_lo, x0), min(x_hi, x1)
        y_lo, y_hi = max(y_lo, y0), min(y_hi, y1)
        if x_lo > x_hi or y_lo > y_hi:
            raise ValueError(f"{what}: its region {region!r} leaves no room inside the walls "
                             f"for a disc of radius {radius:.2f} m")
    occupied = np.asarray(occupied, dtype=float).reshape(-1, 3)
    bases = np.asarray(bases, dtype=float).reshape(-1, 3)
    best, best_gap = ((x_lo + x_hi) / 2, (y_lo + y_hi) / 2), -math.inf
    for _ in range(max_tries):
        x, y = float(rng.uniform(x_lo, x_hi)), float(rng.uniform(y_lo, y_hi))
        gap = math.inf
        if len(occupied):
            d = np.hypot(occupied[:, 0] - x, occupied[:, 1] - y) - occupied[:, 2] - radius
            gap = float(d.min())
        if avoid_bases and len(bases):
            # the object's centre must stay outside, with its body clear of the disc too
            d = np.hypot(bases[:, 0] - x, bases[:, 1] - y) - bases[:, 2] - radius
            gap = min(gap, float(d.min()))
        if gap >= PLACE_MARGIN:
            return x, y
        if gap > best_gap:
            best, best_gap = (x, y), gap
    log.warning("no free place for %s (radius %.2f m) after %d tries; using the least "
                "crowded one (gap %.3f m)", what, radius, max_tries, best_gap)
    return best


Pose = tuple[float, float, float]


def object_wall_clearance(configured: float | None, robot_footprints: Sequence[float]) -> float:
    """Least distance of a random object's centre from each wall (`world.object_wall_clearance`;
    None: the largest robot footprint plus PLACE_MARGIN)."""
    if configured is not None:
        return configured
    return max(robot_footprints, default=0.0) + PLACE_MARGIN


def initial_places(scenario: Scenario, rng: np.random.Generator,
                   base_discs: np.ndarray) -> tuple[list[Pose], list[Pose]]:
    """Start poses (x, y, yaw in radians) of the robots and of the expanded objects.

    Configured positions are taken first; then robots, then objects, each in config order, get
    random free places from `rng` (robots may start on a base, objects may not). A robot without
    a configured yaw gets a random heading; random objects get a random yaw, configured ones 0.
    """
    w = scenario.world
    objects = expand_objects(w.objects)
    foot = [geometry(r.morphology, w.arena.floor_friction).footprint for r in scenario.robots]
    obj_foot = [object_footprint(o.shape, o.width) for o in objects]
    occupied = [(*r.position, f) for r, f in zip(scenario.robots, foot) if r.position is not None]
    occupied += [(*o.position, f) for o, f in zip(objects, obj_foot) if o.position is not None]
    robots: list[Pose] = []
    for r, f in zip(scenario.robots, foot):
        if r.position is None:
            x, y = free_place(rng, w.arena.size, f, np.array(occupied), base_discs,
                              avoid_bases=False, what=f"robot {r.id!r}", region=r.region)
            occupied.append((x, y, f))
        else:
            x, y = r.position
        yaw = math.radians(r.yaw) if r.yaw is not None else float(rng.uniform(-math.pi, math.pi))
        robots.append((x, y, yaw))
    placed: list[Pose] = []
    clearance = object_wall_clearance(w.object_wall_clearance, foot)
    for j, (o, f) in enumerate(zip(objects, obj_foot)):
        if o.position is None:
            x, y = free_place(rng, w.arena.size, f, np.array(occupied), base_discs,
                              what=object_name(j, o.shape, o.width), region=o.region,
                              wall_clearance=clearance)
            occupied.append((x, y, f))
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:
            (x, y), yaw = o.position, 0.0
        placed.append((x, y, yaw))
    return robots, placed
