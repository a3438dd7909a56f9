"""The simulation: one PyBullet world stepped one control period at a time (DESIGN.md "Time").

`Simulation` owns a DIRECT physics client of its own (every call passes its `physicsClientId`,
so several simulations can live in one process), builds the arena, robots and objects from a
`Scenario`, applies robots' commands, steps the physics, evaluates the rules (deliveries,
respawn, grasps) and produces perceptions and ground truth. It does no networking and no I/O
except `render_png`; the world process loop and the CLI drive it.

Determinism: the same scenario and generator give bit-identical events and perceptions.
PyBullet in DIRECT mode is deterministic when worlds are created and stepped by the same calls,
so bodies are created in a fixed order (floor, walls, bases, robots, objects, each in config
order), all randomness (free places, headings, respawns) is drawn from the generator passed in,
and everything iterates in config order.

Placement: random objects (at the start, respawned, put back) keep `world.object_wall_clearance`
from the walls (default: the largest robot's footprint + PLACE_MARGIN, room to take them from
every side); with `world.wall_reset_seconds` an object that has lain that long within that band
of a wall, not held, is put back at a free place ("respawned", detail from_wall = 1), as an
experimenter would (the thesis is silent; a robot that can only push cannot get it off a wall).

Tick k → k + 1: the stored command of every live robot is applied (wheels, LED, gripper), the
physics advances `round(control_period · physics_hz)` substeps of 1/physics_hz, then contacts
(bumpers and who last touched each object), slipped grasps and deliveries are evaluated once.
All events of that step carry tick k + 1 and t = (k + 1) · control_period.

Who delivered: the robot holding the object, else the last robot whose body touched it at the
end of a tick (contacts are read once per tick; if two touch it at once, the later one in config
order counts). A held object that is delivered is released ("dropped", detail delivered = 1)
before it respawns.

For controllers: the robot frame's origin is on the floor under the chassis centre (see
`world.perception`); the jaws span x in [length/2, length/2 + gripper_length] and |y| <=
gripper_span/2 in it, and closing seizes an object only if its centre is in there.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from swarm.config import Scenario
from swarm.protocol import (
    Command,
    Perception,
    SelfState,
    Truth,
    TruthObject,
    TruthRobot,
    WorldEvent,
)
from world import rules
from world.arena import (
    ObjectBody,
    build_bases,
    build_floor_and_walls,
    build_object,
    expand_objects,
    free_place,
    initial_places,
    object_name,
    object_wall_clearance,
    place_object,
    wake,
)
from world.body import G, RobotBody
from world.engine import pybullet as p
from world.gripper import Gripper, between_jaws
from world.perception import (
    BaseInfo,
    ObjectInfo,
    Snapshot,
    perceive,
    to_robot_frame,
    yaw_from_quaternions,
)

log = logging.getLogger(__name__)

CONTACT_DISTANCE = 1e-3
"""Contact points further apart than this (m) do not count as touching."""
MAX_PENDING_EVENTS = 256
"""Most events queued for one robot (a frozen one may collect some); the oldest go first."""


class Simulation:
    """The physical world of one scenario (see the module docstring)."""

    def __init__(self, scenario: Scenario, rng: np.random.Generator):
        self.scenario = scenario
        w = scenario.world
        self._rng = rng
        self.control_period = w.control_period
        self.substeps = max(1, round(w.control_period * w.physics_hz))
        self._dt = 1.0 / w.physics_hz
        self._client = c = p.connect(p.DIRECT)
        p.setGravity(0, 0, -G, physicsClientId=c)
        p.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=1,
                                    numSolverIterations=w.solver_iterations,
                                    deterministicOverlappingPairs=1, physicsClientId=c)
        self._floor = build_floor_and_walls(c, w.arena)
        build_bases(c, w.bases)
        self._bases = [BaseInfo(b.id, b.position[0], b.position[1], b.radius) for b in w.bases]
        self._base_discs = np.array([[b.x, b.y, b.radius] for b in self._bases]).reshape(-1, 3)
        self._base_value = [b.value for b in w.bases]
        self._base_height = np.array([b.height for b in w.bases], dtype=float)

        self.robot_ids: tuple[str, ...] = scenario.robot_ids
        self._index = {rid: i for i, rid in enumerate(self.robot_ids)}
        robot_poses, object_poses = initial_places(scenario, rng, self._base_discs)
        self._robots: list[RobotBody] = []
        self._grippers: list[Gripper] = []
        for r, (x, y, yaw) in zip(scenario.robots, robot_poses):
            body = RobotBody(c, r.morphology, w.arena.floor_friction, (x, y), yaw)
            self._robots.append(body)
            self._grippers.append(Gripper(c, body.body, body.geom, r.morphology.closing_force,
                                          r.morphology.lifting_force))
        self._object_cfgs = expand_objects(w.objects)
        self._objects: list[ObjectBody] = [
            build_object(c, j, cfg, (x, y), yaw)
            for j, (cfg, (x, y, yaw)) in enumerate(zip(expand_objects(w.objects), object_poses))]
        self._object_info = [ObjectInfo(o.id, o.shape, o.width, o.height, o.mass, o.friction)
                             for o in self._objects]
        self._object_of_body = {o.body: o.id for o in self._objects}
        self._rest_z = np.array([o.rest_z for o in self._objects])
        self._range = np.array([r.sensor.range for r in scenario.robots], dtype=float)
        self._fov = np.array([r.sensor.fov for r in scenario.robots], dtype=float)
        self._base_z = np.array([b.geom.base_z for b in self._robots])

        self._cmds = [Command(tick=0) for _ in self.robot_ids]
        self._bumper = [False] * len(self._robots)
        self._last_toucher = [-1] * len(self._objects)
        self._wall_time = np.zeros(len(self._objects))  # s each object has lain at a wall
        self._clearance = object_wall_clearance(w.object_wall_clearance,
                                                [r.geom.footprint for r in self._robots])
        """Least distance of a random object's centre from the walls (placement, resets)."""
        self._pending: list[list[WorldEvent]] = [[] for _ in self.robot_ids]
        self.tick = 0
        self._read_state()
        self._in_base = self._containing_base()
        log.info("world ready: %d robots, %d objects, %d bases, %d substeps of %.4f s per tick",
                 len(self._robots), len(self._objects), len(self._bases), self.substeps, self._dt)

    # ------------------------------------------------------------------ state

    @property
    def t(self) -> float:
        """Simulated seconds since the start."""
        return self.tick * self.control_period

    def _read_state(self) -> None:
        """Cache every body's pose and velocity after a step (perceptions read the cache)."""
        c = self._client
        n, m = len(self._robots), len(self._objects)
        self._rob_pos = np.empty((n, 3))
        self._rob_orn = np.empty((n, 4))
        self._rob_vel = np.empty((n, 3))
        self._rob_angvel = np.empty((n, 3))
        for i, r in enumerate(self._robots):
            pos, orn = p.getBasePositionAndOrientation(r.body, physicsClientId=c)
            vel, ang = p.getBaseVelocity(r.body, physicsClientId=c)
            self._rob_pos[i], self._rob_orn[i], self._rob_vel[i], self._rob_angvel[i] = (
                pos, orn, vel, ang)
        self._obj_pos = np.empty((m, 3))
        self._obj_orn = np.empty((m, 4))
        for j, o in enumerate(self._objects):
            self._obj_pos[j], self._obj_orn[j] = p.getBasePositionAndOrientation(
                o.body, physicsClientId=c)
        self._rob_yaw = yaw_from_quaternions(self._rob_orn)
        self._obj_yaw = yaw_from_quaternions(self._obj_orn)

    def _held_ids(self) -> set[int]:
        return {g.held.id for g in self._grippers if g.held is not None}

    # ------------------------------------------------------------------ commands

    def apply(self, robot_id: str, cmd: Command) -> None:
        """Store `cmd` as the robot's current command (used from the next step on).

        Motor values are clipped to [-1, 1] (non-finite ones become 0); a frozen robot ignores
        commands."""
        i = self._index[robot_id]
        if self._robots[i].frozen:
            return
        motor = tuple(float(np.clip(v, -1.0, 1.0)) if math.isfinite(v) else 0.0
                      for v in (tuple(cmd.motor) + (0.0, 0.0))[:2])
        led = float(cmd.led) if math.isfinite(cmd.led) else 0.0
        self._cmds[i] = Command(tick=cmd.tick, motor=motor, grip=bool(cmd.grip),
                                lift=bool(cmd.lift), led=led)

    def freeze(self, robot_id: str) -> None:
        """Stop the robot's body and pin it in place; its commands are ignored until unfrozen."""
        i = self._index[robot_id]
        self._robots[i].freeze()

    def unfreeze(self, robot_id: str) -> None:
        """Release a frozen robot. Its motors stay stopped until a new command arrives; grip,
        lift and LED keep their last values so the gripper does not drop what it holds."""
        i = self._index[robot_id]
        body = self._robots[i]
        if not body.frozen:
            return
        body.unfreeze()
        old = self._cmds[i]
        self._cmds[i] = Command(tick=old.tick, motor=(0.0, 0.0), grip=old.grip, lift=old.lift,
                                led=old.led)

    # ------------------------------------------------------------------ stepping

    def step(self) -> list[WorldEvent]:
        """Advance one control period; returns this step's events (tick/t of the new tick)."""
        tick = self.tick + 1
        t = tick * self.control_period
        events: list[WorldEvent] = []

        def event(kind: str, robot: int, obj: int, base: str = "",
                  detail: dict[str, float] | None = None) -> None:
            rid = self.robot_ids[robot] if robot >= 0 else ""
            events.append(WorldEvent(kind=kind, tick=tick, t=t, robot=rid, object=obj,
                                     base=base, detail=detail or {}))

        self._control(event)
        c = self._client
        for _ in range(self.substeps):
            for g in self._grippers:
                g.substep(self._dt)
            p.stepSimulation(physicsClientId=c)
        self.tick = tick
        self._read_state()
        self._contacts()
        self._check_grasps(event)
        self._deliveries(event)
        self._wall_resets(event)
        for e in events:
            if e.robot:
                queue = self._pending[self._index[e.robot]]
                queue.append(e)
                if len(queue) > MAX_PENDING_EVENTS:
                    log.warning("robot %s has %d unread events; dropping the oldest (%s at tick "
                                "%d)", e.robot, len(queue), queue[0].kind, queue[0].tick)
                    del queue[0]
        return events

    def _control(self, event) -> None:
        """Apply each live robot's command: wheels, LED and gripper (in config order)."""
        held = self._held_ids()
        for i, (body, grip, cmd) in enumerate(zip(self._robots, self._grippers, self._cmds)):
            if body.frozen:
                continue
            body.drive(*cmd.motor)
            body.set_led(cmd.led)
            candidate = None
            if cmd.grip and grip.state == "open" and grip.height == 0.0:
                candidate = self._jaw_candidate(i, held)
            for kind, obj in grip.command(cmd.grip, cmd.lift, candidate):
                if kind == "picked":
                    held.add(obj)
                    self._last_toucher[obj] = i
                event(kind, i, obj)

    def _jaw_candidate(self, i: int, held: set[int]) -> ObjectBody | None:
        """The free object whose centre is between robot i's jaws, nearest the jaws' mouth."""
        if not self._objects:
            return None
        geom = self._robots[i].geom
        rx, ry = to_robot_frame(self._rob_pos[i:i + 1, :2], self._rob_yaw[i:i + 1],
                                self._obj_pos[:, :2])
        ground = self._rob_pos[i, 2] - geom.base_z
        bottom = self._obj_pos[:, 2] - self._rest_z - ground
        widths = np.array([o.width for o in self._objects])
        mask = between_jaws(rx[0], ry[0], bottom, widths, geom)
        best, best_d = None, math.inf
        for j in np.flatnonzero(mask):
            if j in held:
                continue
            d = (rx[0, j] - geom.front) ** 2 + ry[0, j] ** 2
            if d < best_d:
                best, best_d = self._objects[j], d
        return best

    def _contacts(self) -> None:
        """Bumpers, and which robot last touched each object (once per tick)."""
        c = self._client
        for i, body in enumerate(self._robots):
            held = self._grippers[i].held
            held_body = held.body if held is not None else -2
            bump = False
            for cp in p.getContactPoints(bodyA=body.body, physicsClientId=c):
                if cp[8] > CONTACT_DISTANCE:
                    continue
                other = cp[2] if cp[1] == body.body else cp[1]
                if other == self._floor:
                    continue
                j = self._object_of_body.get(other)
                if j is not None:
                    self._last_toucher[j] = i
                if other != held_body:
                    bump = True
            self._bumper[i] = bump

    def _check_grasps(self, event) -> None:
        """Release grasps whose object slipped out of the jaws."""
        for i, g in enumerate(self._grippers):
            if g.held is None:
                continue
            j = g.held.id
            rot = np.array(p.getMatrixFromQuaternion(self._rob_orn[i])).reshape(3, 3)
            if g.slipped(self._rob_pos[i], rot, self._obj_pos[j]):
                g.release()
                event("dropped", i, j, detail={"slipped": 1.0})
            else:
                self._last_toucher[j] = i

    def _containing_base(self) -> np.ndarray:
        bottom = self._obj_pos[:, 2] - np.array([o.rest_z for o in self._objects])
        return rules.containing_base(self._obj_pos[:, :2], self._base_discs[:, :2], self._base_discs[:, 2],
                                     bottom, self._base_height)

    def _deliveries(self, event) -> None:
        """Objects whose centre entered a base: delivered, released, respawned."""
        if not self._bases or not self._objects:
            return
        now = self._containing_base()
        carried_only = self.scenario.world.deliveries == "carried"
        for j in rules.entries(self._in_base, now):
            b = int(now[j])
            robot = self._last_toucher[j]
            holder = next((i for i, g in enumerate(self._grippers)
                           if g.held is not None and g.held.id == j), -1)
            if holder >= 0:
                robot = holder
            elif carried_only:  # pushed in: nobody delivered it (`world.deliveries`)
                if self.scenario.world.respawn:
                    x, y = self._respawn(int(j))
                    now[j] = -1
                    self._last_toucher[j] = -1
                    event("respawned", -1, int(j), detail={"x": x, "y": y, "pushed": 1.0})
                continue
            event("delivered", robot, int(j), self._bases[b].id,
                  {"value": float(self._base_value[b])})
            if holder >= 0:
                self._grippers[holder].release()
                event("dropped", holder, int(j), detail={"delivered": 1.0})
            if self.scenario.world.respawn:
                x, y = self._respawn(int(j))
                now[j] = -1
                self._last_toucher[j] = -1
                event("respawned", -1, int(j), detail={"x": x, "y": y})
        self._in_base = now

    def _wall_resets(self, event) -> None:
        """Objects left at a wall for `world.wall_reset_seconds` are put at a new free place."""
        w = self.scenario.world
        if w.wall_reset_seconds is None or not self._objects:
            return
        held = np.zeros(len(self._objects), dtype=bool)
        held[list(self._held_ids())] = True
        at = rules.near_wall(self._obj_pos[:, :2], w.arena.size, self._clearance) & ~held
        self._wall_time = np.where(at, self._wall_time + self.control_period, 0.0)
        for j in np.flatnonzero(self._wall_time >= w.wall_reset_seconds - 1e-9):
            x, y = self._respawn(int(j))
            self._wall_time[j] = 0.0
            self._last_toucher[j] = -1
            self._in_base[j] = -1
            event("respawned", -1, int(j), detail={"x": x, "y": y, "from_wall": 1.0})

    def _respawn(self, j: int) -> tuple[float, float]:
        obj = self._objects[j]
        occupied = [(*self._rob_pos[i, :2], r.geom.footprint) for i, r in enumerate(self._robots)]
        occupied += [(*self._obj_pos[k, :2], o.footprint)
                     for k, o in enumerate(self._objects) if k != j]
        x, y = free_place(self._rng, self.scenario.world.arena.size, obj.footprint,
                          np.array(occupied), self._base_discs,
                          what=object_name(j, obj.shape, obj.width),
                          region=self._object_cfgs[j].region,
                          wall_clearance=self._clearance)
        yaw = float(self._rng.uniform(-math.pi, math.pi))
        place_object(self._client, obj, (x, y), yaw)
        self._obj_pos[j] = (x, y, obj.rest_z)
        self._obj_orn[j] = p.getQuaternionFromEuler([0, 0, yaw])
        self._obj_yaw[j] = yaw_from_quaternions(self._obj_orn[j])[0]
        return x, y

    # ------------------------------------------------------------------ snapshots

    def snapshot(self) -> dict:
        """The state needed to go on after a crash (plain data for JSON): the tick, every body's
        pose and velocity, the robots' commands and grippers (what they hold), who touched each
        object last, which base holds it, and the respawn generator's state."""
        c = self._client

        def body_state(body: int) -> list[list[float]]:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
            vel, ang = p.getBaseVelocity(body, physicsClientId=c)
            return [list(pos), list(orn), list(vel), list(ang)]

        robots = []
        for body, grip, cmd in zip(self._robots, self._grippers, self._cmds):
            robots.append({"body": body_state(body.body), "motor": list(cmd.motor), "grip": cmd.grip,
                           "lift": cmd.lift, "led": cmd.led, "gripper": grip.state,
                           "lift_target": grip.lift_target, "height": grip.height,
                           "held": grip.held.id if grip.held is not None else -1})
        return {"tick": self.tick, "robots": robots,
                "objects": [body_state(o.body) for o in self._objects],
                "last_toucher": list(self._last_toucher), "in_base": self._in_base.tolist(),
                "wall_time": self._wall_time.tolist(),
                "rng": self._rng.bit_generator.state}

    def restore(self, snap: dict) -> None:
        """Put the world back into the state of `snapshot()` (of the same scenario).

        Choice: a held object is seized again from its restored pose, so the grasp keeps the
        relative pose it had; a lift in mid-motion resumes from the snapshot's height."""
        c = self._client
        if len(snap["robots"]) != len(self._robots) or len(snap["objects"]) != len(self._objects):
            raise ValueError("the snapshot is of another scenario (robot or object count differs)")

        def put(body: int, st: list[list[float]]) -> None:
            p.resetBasePositionAndOrientation(body, st[0], st[1], physicsClientId=c)
            p.resetBaseVelocity(body, st[2], st[3], physicsClientId=c)

        for g in self._grippers:
            g.release()
        for o, st in zip(self._objects, snap["objects"]):
            put(o.body, st)
            wake(c, o)
        for i, (body, grip, rs) in enumerate(zip(self._robots, self._grippers, snap["robots"])):
            put(body.body, rs["body"])
            self._cmds[i] = Command(tick=int(snap["tick"]), motor=tuple(rs["motor"]), grip=bool(rs["grip"]),
                                    lift=bool(rs["lift"]), led=float(rs["led"]))
            grip.lift_target, grip.height = bool(rs["lift_target"]), float(rs["height"])
            if rs["held"] >= 0:
                grip.seize(self._objects[int(rs["held"])])
            grip.state = rs["gripper"]
        self._last_toucher = [int(v) for v in snap["last_toucher"]]
        self._in_base = np.asarray(snap["in_base"], dtype=self._in_base.dtype)
        self._wall_time = np.asarray(snap.get("wall_time", np.zeros(len(self._objects))), dtype=float)
        self._rng.bit_generator.state = snap["rng"]
        self.tick = int(snap["tick"])
        self._pending = [[] for _ in self.robot_ids]
        self._read_state()

    # ------------------------------------------------------------------ outputs

    def perceptions(self) -> dict[str, Perception]:
        """Every robot's perception at the current tick (frozen robots too); each one carries
        the robot's own events since its previous perception.

        A frozen robot's process is gone, so nobody receives its perceptions: its events (e.g.
        the delivery its last push made, in the very tick it was lost) stay queued, and its
        perceptions carry none, until it is unfrozen; its first perception after that carries
        them all, with their original tick and time."""
        heading = np.stack([np.cos(self._rob_yaw), np.sin(self._rob_yaw)], axis=1)
        v = (self._rob_vel[:, :2] * heading).sum(axis=1)
        selves = [SelfState(v=float(v[i]), w=float(self._rob_angvel[i, 2]), gripper=g.state,
                            lifted=g.lifted, bumper=self._bumper[i],
                            holding=g.held.id if g.held is not None else -1)
                  for i, g in enumerate(self._grippers)]
        snap = Snapshot(robot_xy=self._rob_pos[:, :2],
                        robot_ground_z=self._rob_pos[:, 2] - self._base_z,
                        robot_yaw=self._rob_yaw, object_xyz=self._obj_pos,
                        object_yaw=self._obj_yaw)
        frozen = [body.frozen for body in self._robots]
        events = [[] if f else queue for queue, f in zip(self._pending, frozen)]
        self._pending = [queue if f else [] for queue, f in zip(self._pending, frozen)]
        return perceive(self.tick, self.t, snap, self.robot_ids, self._range, self._fov,
                        [cmd.led for cmd in self._cmds], selves, self._object_info, self._bases,
                        events)

    def truth(self) -> Truth:
        """Ground-truth poses in the world frame (for monitors, never for robots)."""
        robots = tuple(TruthRobot(rid, float(self._rob_pos[i, 0]), float(self._rob_pos[i, 1]),
                                  float(self._rob_yaw[i]), float(self._cmds[i].led))
                       for i, rid in enumerate(self.robot_ids))
        objects = tuple(TruthObject(o.id, *map(float, self._obj_pos[j]))
                        for j, o in enumerate(self._objects))
        return Truth(tick=self.tick, t=self.t, robots=robots, objects=objects)

    def render_rgb(self, size: int = 480) -> np.ndarray:
        """A top-down picture of the arena as an RGB array (size, size, 3) of uint8."""
        from world.render import top_down_image

        return top_down_image(self._client, self.scenario.world.arena.size, size)

    def render_png(self, path: str | Path) -> None:
        """Write a top-down picture of the arena (about 480x480) to `path`."""
        from world.render import render_top_down

        render_top_down(self._client, self.scenario.world.arena.size, path)

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self._client is not None and self._client >= 0:
            try:
                p.disconnect(physicsClientId=self._client)
            finally:
                self._client = -1

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
