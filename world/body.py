"""A robot body built from its morphology (thesis §7: Pioneer2DX-like; Tab. 9.2 parameters).

One PyBullet multibody per robot, kept lean because joints and contacts are what the physics
costs (NOTES.md):

- base: the chassis box (length x width x height, `morphology.mass`) plus the two gripper jaws
  as fixed collision prongs on its front (for form "barb" with inward hooks at their tips; see
  `world.gripper`), all one compound shape. With `morphology.rear = "round"` the chassis is a
  box from the wheel axle to the front and a cylinder of the chassis' width about the axle, so
  that every point behind the axle stays within half the width of it: turning on the spot, the
  axle's midpoint is the centre of rotation, and a box's rear corner then swings out by up to
  its distance from the axle (0.33 m for the default chassis, against 0.19 m to its side),
  which pins a box that lies flush along a wall (it can only slide along it); the round back
  lets it turn away. Where the chassis ahead of the axle is shorter than half its width (the
  default: 0.167 m against 0.19 m) the cylinder's front bulges that much past the front face
  into the mouth, 2.3 cm at the centre for the default chassis (an object is then seized 2.3 cm
  less deep; ch7's grasps, docs/results/ch7-round-rear, lost none). The centre of mass stays at
  the chassis centre in both;
- links 0, 1: left and right driven wheels, revolute joints under PyBullet velocity motors.
  Their collision shape is a sphere (one contact point with the floor: stable and cheap), their
  visual a cylinder;
- link 2: a fixed link holding two frictionless caster spheres, a rear one that carries part of
  the weight and a front one a few millimetres above the floor that only touches when the robot
  tips forward (e.g. lifting a heavy object), and the LED visual on top.

Heterogeneity is physical, never a lookup table. `motor_power` (kg, "heaviest mass it can push")
sets the wheels' torque limit: total drive force F = motor_power · g · floor_friction ·
REFERENCE_OBJECT_FRICTION, i.e. exactly what it takes to slide `motor_power` kg of the most
grippy object of Tab. 9.3 (friction 1.0) over this floor; lighter or more slippery objects need
less (f·F_floor·m·g). Whether a push succeeds is then decided by the solver. `motor_speed` and
`turn_speed` scale the velocity targets of the wheels through differential drive: motor[0] →
forward speed, motor[1] → yaw rate.

What keeps that threshold sharp (tests/world/test_body.py: 0.8x the needed power does not creep,
1.2x pushes at speed, for 1-20 kg and friction 0.5-1.0, with 10 solver iterations; narrow
tall objects, e.g. 0.04 m wide and 0.18 m high, tip over when pushed and then roll, as they
should):

- no vertical friction on chassis and jaws (anisotropic friction [1, 1, 0] in the chassis
  frame). The vertical friction at a pushing face is statically indeterminate, and PyBullet's
  iterative solver picked arbitrary values: it lifted a pushed object by up to a fifth of its
  weight (so 0.8x the needed force slid it: the "creep") or hung the robot's nose on a heavy
  object (taking the load off the wheels: the 20 kg stall). Horizontal friction (robots and
  objects sliding along the chassis or the jaws) is unchanged.
- the wheels carry the reflected rotor inertia of a gear motor (GEAR_INERTIA; a bare 0.5 kg
  sphere has 1.3e-3 kg·m², a geared motor adds about ten times that at the wheel). Without it
  the wheels are 50-100x lighter than chassis and object, the sequential-impulse solver does not
  converge in 10 iterations, and the motor delivered about 2/3 of its torque limit while
  pushing hard: a 20 kg object went at 4 cm/s whatever the power.
- traction: the tyres' friction is raised with the drive force until the wheels can transmit
  TRACTION_MARGIN · F before slipping, on the load they keep while pushing with F: the push
  acts at PUSH_HEIGHT above the floor and tips load from the wheels onto the rear caster
  (F · PUSH_HEIGHT / wheelbase). PyBullet caps the combined friction coefficient at
  MAX_COMBINED_FRICTION, so a robot too light for its motor_power cannot transmit it: its drive
  force is then limited to what the tyres transmit (a warning is logged), rather than letting
  the wheels spin and hammer the object forward in stick-slip. The default 9 kg chassis
  transmits up to about 200 N: motor_power 25 on the default floor (friction 0.8), 20 on a
  floor of friction 1.0.

Departures: the Pioneer2DX has a rear caster only; the front anti-tip caster is added so that a
lifted load cannot tip the body onto its jaws (which would make lifting a matter of luck).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from swarm.config import MorphologyConfig
from world.engine import pybullet as p

log = logging.getLogger(__name__)

G = 9.81
"""Gravity, m/s²."""
WHEEL_RADIUS = 0.08
"""Wheel radius, metres (Pioneer2DX: 0.0975)."""
WHEEL_MASS = 0.5
"""Mass of each wheel, kg (added to the chassis mass)."""
WHEEL_X_FRACTION = 0.12
"""Wheel axle ahead of the chassis centre, as a fraction of the chassis length."""
CASTER_RADIUS = 0.03
"""Radius of the caster spheres, metres."""
CASTER_MASS = 0.05
"""Mass of the caster link, kg."""
ANTI_TIP_GAP = 0.005
"""Height of the front caster above the floor when the robot stands level, metres."""
GROUND_CLEARANCE = 0.02
"""Height of the chassis underside (and of the jaws' lower edge) above the floor, metres."""
JAW_THICKNESS = 0.02
"""Thickness of each jaw prong, metres."""
JAW_HEIGHT = 0.12
"""Height of the jaw prongs, metres; objects are seized by their lower part."""
BARB_DEPTH = 0.03
"""How far a barb (form "barb") reaches inwards from each jaw's tip, metres (at most span/4)."""
CHASSIS_FRICTION = 0.5
"""Lateral friction of chassis and jaws (horizontal only, see CHASSIS_ANISOTROPY)."""
CHASSIS_ANISOTROPY = (1.0, 1.0, 0.0)
"""Friction scale along the chassis' x, y, z: no vertical friction on chassis and jaws."""
REFERENCE_OBJECT_FRICTION = 1.0
"""Object friction for which `motor_power` kg is exactly the pushing limit (top of Tab. 9.3)."""
TRACTION_MARGIN = 1.5
"""Tyre grip (on the load the wheels keep while pushing) is at least this multiple of the drive
force."""
PUSH_HEIGHT = 0.05
"""Height above the floor at which a pushed object's reaction acts on the chassis front,
metres (the resultant of the contact points measured 0.02-0.09 m for Tab. 9.3 objects)."""
MIN_WHEEL_FRICTION = 1.0
"""Lowest tyre friction coefficient."""
MAX_COMBINED_FRICTION = 10.0
"""PyBullet clamps the product of two surfaces' friction coefficients to this."""
GEAR_INERTIA = 0.012
"""Reflected rotor inertia of each wheel's gear motor about the axle, kg·m² (rotor about
3e-5 kg·m² times a gear ratio of 20 squared); added to the wheel's own inertia."""
LED_LEVELS = 16
"""The LED colour changes only when the shown value moves to another of these levels."""

LEFT_WHEEL, RIGHT_WHEEL, CASTER_LINK = 0, 1, 2


@dataclass(frozen=True)
class BodyGeometry:
    """Quantities derived from a morphology, in the robot frame (origin on the floor under the
    chassis centre, x forward, y left)."""

    length: float
    width: float
    height: float
    base_z: float
    """Height of the chassis centre (the multibody's base frame) when standing on the floor."""
    front: float
    """x of the chassis front face, where the jaws start."""
    jaw_depth: float
    """Length of the jaws along x (gripper_length)."""
    half_span: float
    """Half the opening between the jaws' inner faces."""
    jaw_top: float
    """Height of the jaws' upper edge above the floor."""
    barb: float
    """Inward reach of the barbs at the jaw tips (0 for form "normal")."""
    wheel_x: float
    rear: float
    """x of the chassis' back (-length / 2 for a square rear, wheel_x - width / 2 for a round one)."""
    track: float
    """Distance between the wheels' contact points, metres."""
    rated_force: float
    """Drive force that `motor_power` stands for, N."""
    drive_force: float
    """Total force the wheels can exert, N: the rated force unless the robot is too light for
    its tyres to transmit it (then what they can)."""
    wheel_torque: float
    """Torque limit of each wheel motor, N·m."""
    wheel_friction: float
    total_mass: float
    footprint: float
    """Radius of a circle around the origin covering chassis and jaws from above."""


def geometry(m: MorphologyConfig, floor_friction: float) -> BodyGeometry:
    """Derive the body's geometry and motor limits from its morphology and the floor."""
    length, width, height = m.chassis
    base_z = GROUND_CLEARANCE + (height - GROUND_CLEARANCE) / 2
    wheel_x = WHEEL_X_FRACTION * length
    track = width - 2 * WHEEL_RADIUS
    rated_force = m.motor_power * G * floor_friction * REFERENCE_OBJECT_FRICTION
    total_mass = m.mass + 2 * WHEEL_MASS + CASTER_MASS
    # load on the wheels: their share of the weight (centre of mass at the chassis centre, rear
    # caster behind), less what pushing with force F at PUSH_HEIGHT tips onto the rear caster
    rear = -length / 2 if m.rear == "square" else wheel_x - width / 2
    caster_x = rear + CASTER_RADIUS + 0.02
    wheelbase = wheel_x - caster_x
    static = -caster_x / wheelbase * total_mass * G
    floor = max(floor_friction, 1e-3)
    max_wheel_friction = max(MIN_WHEEL_FRICTION, MAX_COMBINED_FRICTION / floor)
    grip = max_wheel_friction * floor  # best combined tyre-floor coefficient
    # the largest F that the best tyres transmit with the margin on the load left while pushing
    # with F: TRACTION_MARGIN·F = grip·(static − F·h/wheelbase)
    grip_force = grip * static / (TRACTION_MARGIN + grip * PUSH_HEIGHT / wheelbase)
    drive_force = min(rated_force, grip_force)
    normal = max(static - drive_force * PUSH_HEIGHT / wheelbase, 0.1 * static)
    wheel_friction = max(MIN_WHEEL_FRICTION, TRACTION_MARGIN * drive_force / (floor * normal))
    wheel_friction = min(wheel_friction, max_wheel_friction)
    half_span = m.gripper_span / 2
    front = length / 2
    reach_x = front + m.gripper_length
    reach_y = max(width / 2, half_span + JAW_THICKNESS)
    return BodyGeometry(
        length=length, width=width, height=height, base_z=base_z, front=front,
        jaw_depth=m.gripper_length, half_span=half_span,
        jaw_top=GROUND_CLEARANCE + JAW_HEIGHT,
        barb=min(BARB_DEPTH, m.gripper_span / 4) if m.form == "barb" else 0.0,
        wheel_x=wheel_x, rear=rear, track=track, rated_force=rated_force, drive_force=drive_force,
        wheel_torque=drive_force / 2 * WHEEL_RADIUS, wheel_friction=wheel_friction,
        total_mass=total_mass,
        footprint=math.hypot(max(reach_x, length / 2), reach_y),
    )


def led_rgba(value: float) -> tuple[float, float, float, float]:
    """LED colour of a well-being value: red (low) through yellow (0) to green (high)."""
    s = 0.5 + 0.5 * math.tanh(value)
    return (min(1.0, 2 * (1 - s)), min(1.0, 2 * s), 0.1, 1.0)


def led_level(value: float) -> int:
    """Quantised LED value; the visual is only changed when this changes."""
    return round((0.5 + 0.5 * math.tanh(value)) * (LED_LEVELS - 1))


class RobotBody:
    """The PyBullet body of one robot: drive, LED, freeze. The gripper is `world.gripper`."""

    def __init__(self, client: int, morphology: MorphologyConfig, floor_friction: float,
                 xy: tuple[float, float], yaw: float):
        self.client = client
        self.morphology = morphology
        self.geom = geometry(morphology, floor_friction)
        if self.geom.drive_force < self.geom.rated_force * (1 - 1e-9):
            log.warning("a %.1f kg robot cannot transmit motor_power %.1f kg on this floor: its "
                        "tyres let it push at most %.1f kg", morphology.mass, morphology.motor_power,
                        self.geom.drive_force / (G * floor_friction * REFERENCE_OBJECT_FRICTION))
        self.body = self._build(xy, yaw)
        self._drive: tuple[float, float] | None = None
        self._led: int | None = None
        self._freeze_cid: int | None = None
        self.set_led(0.0)

    # ------------------------------------------------------------------ construction

    def _build(self, xy: tuple[float, float], yaw: float) -> int:
        c, g, m = self.client, self.geom, self.morphology
        z0 = g.base_z
        hz = (g.height - GROUND_CLEARANCE) / 2
        jaw_z = GROUND_CLEARANCE + JAW_HEIGHT / 2 - z0  # jaw centre relative to base frame
        jaw_x = g.front + g.jaw_depth / 2
        jaw_y = g.half_span + JAW_THICKNESS / 2
        if self.morphology.rear == "round":  # box from the axle forward, half disc behind
            chassis = ([(g.wheel_x + g.front) / 2, 0, 0], [(g.front - g.wheel_x) / 2, g.width / 2, hz])
        else:
            chassis = ([0, 0, 0], [g.length / 2, g.width / 2, hz])
        boxes = [chassis,
                 ([jaw_x, jaw_y, jaw_z], [g.jaw_depth / 2, JAW_THICKNESS / 2, JAW_HEIGHT / 2]),
                 ([jaw_x, -jaw_y, jaw_z], [g.jaw_depth / 2, JAW_THICKNESS / 2, JAW_HEIGHT / 2])]
        if jaw_y + JAW_THICKNESS / 2 > g.width / 2:
            # jaws wider than the chassis: a cross bar flush with the front holds them
            boxes.append(([g.front - JAW_THICKNESS / 2, 0, jaw_z],
                          [JAW_THICKNESS / 2, jaw_y + JAW_THICKNESS / 2, JAW_HEIGHT / 2]))
        if g.barb > 0:
            bx = g.front + g.jaw_depth - JAW_THICKNESS / 2
            by = g.half_span - g.barb / 2
            boxes += [([bx, by, jaw_z], [JAW_THICKNESS / 2, g.barb / 2, JAW_HEIGHT / 2]),
                      ([bx, -by, jaw_z], [JAW_THICKNESS / 2, g.barb / 2, JAW_HEIGHT / 2])]
        kinds = [p.GEOM_BOX] * len(boxes)
        radii, lengths = [0.0] * len(boxes), [0.0] * len(boxes)
        colours = [[0.3, 0.36, 0.48, 1.0]] + [[0.15, 0.15, 0.15, 1.0]] * (len(boxes) - 1)
        if self.morphology.rear == "round":
            boxes.append(([g.wheel_x, 0, 0], [0.0, 0.0, 0.0]))
            kinds.append(p.GEOM_CYLINDER)
            radii.append(g.width / 2)
            lengths.append(2 * hz)
            colours.append(colours[0])
        col = p.createCollisionShapeArray(
            kinds, radii=radii, halfExtents=[b[1] for b in boxes], lengths=lengths,
            collisionFramePositions=[b[0] for b in boxes], physicsClientId=c)
        vis = p.createVisualShapeArray(
            kinds, radii=radii, halfExtents=[b[1] for b in boxes], lengths=lengths,
            visualFramePositions=[b[0] for b in boxes], rgbaColors=colours, physicsClientId=c)

        wheel_col = p.createCollisionShape(p.GEOM_SPHERE, radius=WHEEL_RADIUS, physicsClientId=c)
        wheel_vis = p.createVisualShape(p.GEOM_CYLINDER, radius=WHEEL_RADIUS, length=0.04,
                                        rgbaColor=[0.1, 0.1, 0.1, 1.0], physicsClientId=c)
        rear_x = g.rear + CASTER_RADIUS + 0.02
        front_x = g.length / 2 - CASTER_RADIUS - 0.02
        caster_col = p.createCollisionShapeArray(
            [p.GEOM_SPHERE] * 2, radii=[CASTER_RADIUS] * 2,
            collisionFramePositions=[[rear_x, 0, CASTER_RADIUS - z0],
                                     [front_x, 0, CASTER_RADIUS + ANTI_TIP_GAP - z0]],
            physicsClientId=c)
        led_vis = p.createVisualShape(p.GEOM_SPHERE, radius=0.05,
                                      visualFramePosition=[-0.05 * g.length, 0, hz + 0.02],
                                      rgbaColor=list(led_rgba(0.0)), physicsClientId=c)
        # wheel link frames are turned so that their z axis (the cylinder's and the joint's)
        # points along -y: a positive joint velocity then rolls the robot forward
        wheel_orn = p.getQuaternionFromEuler([-math.pi / 2, 0, 0])
        wheel_z = WHEEL_RADIUS - z0
        body = p.createMultiBody(
            baseMass=m.mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=[xy[0], xy[1], z0], baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
            linkMasses=[WHEEL_MASS, WHEEL_MASS, CASTER_MASS],
            linkCollisionShapeIndices=[wheel_col, wheel_col, caster_col],
            linkVisualShapeIndices=[wheel_vis, wheel_vis, led_vis],
            linkPositions=[[g.wheel_x, g.track / 2, wheel_z], [g.wheel_x, -g.track / 2, wheel_z],
                           [0, 0, 0]],
            linkOrientations=[wheel_orn, wheel_orn, [0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]] * 3,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 0, 0],
            linkJointTypes=[p.JOINT_REVOLUTE, p.JOINT_REVOLUTE, p.JOINT_FIXED],
            linkJointAxis=[[0, 0, 1], [0, 0, 1], [0, 0, 1]],
            physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=CHASSIS_FRICTION,
                         anisotropicFriction=list(CHASSIS_ANISOTROPY), linearDamping=0.0,
                         angularDamping=0.0, physicsClientId=c)
        sphere = 0.4 * WHEEL_MASS * WHEEL_RADIUS ** 2
        for wheel in (LEFT_WHEEL, RIGHT_WHEEL):
            # the link's z axis is the axle (see wheel_orn)
            p.changeDynamics(body, wheel, lateralFriction=g.wheel_friction,
                             localInertiaDiagonal=[sphere, sphere, sphere + GEAR_INERTIA],
                             physicsClientId=c)
        p.changeDynamics(body, CASTER_LINK, lateralFriction=0.0, rollingFriction=0.0,
                         spinningFriction=0.0, physicsClientId=c)
        # PyBullet starts revolute joints with a strong default velocity motor; replace it
        self._set_wheels(0.0, 0.0, body)
        return body

    # ------------------------------------------------------------------ actuation

    def _set_wheels(self, left: float, right: float, body: int | None = None) -> None:
        p.setJointMotorControlArray(
            self.body if body is None else body, [LEFT_WHEEL, RIGHT_WHEEL], p.VELOCITY_CONTROL,
            targetVelocities=[left, right], forces=[self.geom.wheel_torque] * 2,
            physicsClientId=self.client)

    def drive(self, forward: float, turn: float) -> None:
        """Set wheel velocity targets from motor fractions in [-1, 1] (differential drive)."""
        forward = max(-1.0, min(1.0, forward))
        turn = max(-1.0, min(1.0, turn))
        if self._drive == (forward, turn):
            return  # motor settings persist in PyBullet; skip the call
        self._drive = (forward, turn)
        v = forward * self.morphology.motor_speed
        w = turn * self.morphology.turn_speed
        half = w * self.geom.track / 2
        self._set_wheels((v - half) / WHEEL_RADIUS, (v + half) / WHEEL_RADIUS)

    def set_led(self, value: float) -> None:
        """Show a well-being value; the visual changes only when its level changes."""
        level = led_level(value)
        if level == self._led:
            return
        self._led = level
        p.changeVisualShape(self.body, CASTER_LINK, rgbaColor=list(led_rgba(value)),
                            physicsClientId=self.client)

    # ------------------------------------------------------------------ freezing

    @property
    def frozen(self) -> bool:
        return self._freeze_cid is not None

    def freeze(self) -> None:
        """Stop the body and pin it where it is (its process is gone)."""
        if self._freeze_cid is not None:
            return
        c = self.client
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        self.drive(0.0, 0.0)
        self._freeze_cid = p.createConstraint(
            self.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
            childFrameOrientation=orn, physicsClientId=c)
        # strong enough that no robot can shove it (the strongest motor is 50 kg-force)
        p.changeConstraint(self._freeze_cid, maxForce=1e5, physicsClientId=c)

    def unfreeze(self) -> None:
        """Release the pin; the body drives again."""
        if self._freeze_cid is None:
            return
        p.removeConstraint(self._freeze_cid, physicsClientId=self.client)
        self._freeze_cid = None
