"""The gripper: fixed jaws, a force-limited grasp, and lifting (thesis Tab. 9.2, §9.7.1.2).

Design (chosen for speed: every joint costs physics time, NOTES.md). The jaws are two fixed
collision prongs on the chassis front (`world.body`), `gripper_span` apart and `gripper_length`
deep, so pushing, and the room an object has between the jaws, are plain contact physics.
Closing the gripper seizes the object whose centre lies between the jaws (and whose width fits
the span) with a fixed PyBullet constraint between chassis and object whose force is limited:

- the object stays on the floor under its own weight while the lift is down: the constraint
  holds it in the chassis' horizontal plane and its orientation but leaves it free along the
  chassis' vertical (a prismatic constraint), and is fixed only while the lift carries it. A
  grasp fixed in all six directions made the object a fourth leg: seized while the chassis
  rocked, it took the robot's weight (49 N under a 1 kg object), unloaded a wheel, and the
  robot could not turn (ctf3, six learners, seed 1: 900 s; tests/world/test_gripper.py).
  `sliding = False` keeps that earlier grasp.
- holding: the jaws press with `closing_force` kg-force each, so friction holds the object with
  at most F_hold = 2 · object friction · closing_force · g. When dragging or pulling it needs
  more than that (a heavy object on a grippy floor), the constraint gives, the object lags
  behind, and once it is SLIP_TOLERANCE away from where the jaws hold it the grasp is lost
  ("dropped"). This is the thesis' "to pull heavier objects the closing force must be higher".
- lifting: the constraint's pivot is raised by LIFT_HEIGHT at LIFT_SPEED while its force is
  limited to min(F_hold, lifting_force · g): an object heavier than the lifting force (or than
  the grip's friction can hold) stays on the floor, slips out, and is dropped.

Form (Tab. 9.2, Fig. 9.11, which the text does not describe further): "barb" jaws carry inward
hooks at their tips (`world.body`) that narrow the mouth, so wide objects no longer get between
the jaws, and that dig into a seized object, so it is held by interlocking as well as friction:
F_hold is BARB_GRIP times that of smooth ("normal") jaws. This is our reading of Tab. 9.4,
which pairs weak closing force with barbs and strong closing force with normal jaws.

Closing with nothing between the jaws gives state "closed"; a closed gripper must open again
before it can seize anything. The raised gripper cannot seize objects on the floor.

Departures from the thesis (Gazebo gripper with moving paddles): the paddles do not move, the
grasp is a force-limited constraint rather than contact friction of moving paddles, and the
lift is a moving constraint pivot rather than a lift joint. The affordances (seizable,
liftable, pullable, pushable) still come out of the physics and the Tab. 9.2 parameters.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from swarm.config import LIFT_HEIGHT  # one value for the world and the robots
from world.arena import ObjectBody, wake
from world.body import BodyGeometry, G
from world.engine import pybullet as p

log = logging.getLogger(__name__)

LIFT_SPEED = 0.2
"""Speed of the lift, m/s (LIFT_HEIGHT in 0.4 s)."""
SLIP_TOLERANCE = 0.04
"""A held object further than this from where the jaws hold it has slipped out (m)."""
BARB_GRIP = 2.0
"""Barbed jaws hold this many times what smooth jaws hold with the same closing force."""
JAW_TOLERANCE = 0.01
"""Slack when deciding whether an object's centre is between the jaws (m)."""


def between_jaws(rel_x: np.ndarray, rel_y: np.ndarray, bottom_z: np.ndarray, width: np.ndarray,
                 geom: BodyGeometry) -> np.ndarray:
    """Mask of objects that a closing gripper seizes, from robot-frame positions.

    An object qualifies when its centre lies between the jaws (front face to jaw tips, and
    inside the span), it fits the span, and its lower edge is below the jaws' upper edge.
    """
    inside_x = (rel_x >= geom.front - JAW_TOLERANCE) & (
        rel_x <= geom.front + geom.jaw_depth + JAW_TOLERANCE)
    inside_y = np.abs(rel_y) <= geom.half_span
    fits = width <= 2 * geom.half_span + 1e-9
    low = bottom_z < geom.jaw_top
    return inside_x & inside_y & fits & low


class Gripper:
    """State of one robot's gripper and its grasp constraint."""

    def __init__(self, client: int, robot_body: int, geom: BodyGeometry, closing_force: float,
                 lifting_force: float):
        self.client = client
        self.robot_body = robot_body
        self.geom = geom
        self.closing_force = closing_force
        self.lifting_force = lifting_force
        self.state = "open"
        self.held: ObjectBody | None = None
        self.lift_target = False
        self.height = 0.0
        """Current height of the lift above its lowered position, metres."""
        self._cid: int | None = None
        self.sliding = True
        """The grasp leaves a held object free along the chassis' vertical while the lift is
        down (False: one fixed constraint throughout, the earlier grasp)."""
        self._sliding = False
        self._child_orn = (0.0, 0.0, 0.0, 1.0)
        self._pivot = np.zeros(3)  # object position in the chassis frame at grasp time
        self._down_axis = np.zeros(3)  # -z of the chassis frame, in the object's frame

    # ------------------------------------------------------------------ queries

    @property
    def lifted(self) -> bool:
        """Whether the gripper is in its raised position."""
        return self.lift_target and self.height >= LIFT_HEIGHT - 1e-9

    def hold_force(self, obj: ObjectBody) -> float:
        """Force (N) with which the closed jaws hold `obj`: friction of both jaws, more with barbs."""
        grip = BARB_GRIP if self.geom.barb > 0 else 1.0
        return grip * 2.0 * obj.friction * self.closing_force * G

    def _max_force(self) -> float:
        assert self.held is not None
        f = self.hold_force(self.held)
        if self.lift_target or self.height > 0.0:
            f = min(f, self.lifting_force * G)
        return f

    # ------------------------------------------------------------------ commands

    def command(self, grip: bool, lift: bool,
                candidate: ObjectBody | None) -> list[tuple[str, int]]:
        """Apply a command's grip and lift; `candidate` is the object between the jaws, if
        any. Returns what happened as (event kind, object id): "picked" or "dropped"."""
        events: list[tuple[str, int]] = []
        if lift != self.lift_target:
            self.lift_target = lift
            if self._cid is not None and lift and self._sliding:
                self._constrain(sliding=False)  # the lift carries the object: fixed
            elif self._cid is not None:
                p.changeConstraint(self._cid, maxForce=self._max_force(), physicsClientId=self.client)
        if not grip:
            if self.held is not None:
                events.append(("dropped", self.held.id))
                self.release()
            self.state = "open"
        elif self.state == "open":
            if candidate is not None and self.height == 0.0:
                self._grasp(candidate)
                events.append(("picked", candidate.id))
            else:
                self.state = "closed"
        return events

    def _grasp(self, obj: ObjectBody, lifted_by: float = 0.0) -> None:
        """Seize `obj` where it is; `lifted_by`: how far the lift already raised it (a restore),
        so that the pivot is where the jaws hold it with the lift down."""
        c = self.client
        wake(c, obj)
        rpos, rorn = p.getBasePositionAndOrientation(self.robot_body, physicsClientId=c)
        opos, oorn = p.getBasePositionAndOrientation(obj.body, physicsClientId=c)
        inv_pos, inv_orn = p.invertTransform(rpos, rorn)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, opos, oorn)
        rel_pos = (rel_pos[0], rel_pos[1], rel_pos[2] - lifted_by)
        child_orn = p.invertTransform([0, 0, 0], rel_orn)[1]  # chassis orientation in object frame
        self.held = obj
        self.state = "holding"
        self._pivot = np.array(rel_pos)
        self._child_orn = child_orn
        rot = np.array(p.getMatrixFromQuaternion(child_orn)).reshape(3, 3)
        self._down_axis = rot @ np.array([0.0, 0.0, -1.0])
        self._constrain(sliding=self.sliding and not lifted_by and not self.lift_target)
        log.debug("robot body %d seized object %d", self.robot_body, obj.id)

    def _constrain(self, sliding: bool) -> None:
        """(Re)make the grasp's constraint: fixed, or, with `sliding`, free along the chassis'
        vertical (the object stands on the floor under its own weight)."""
        c = self.client
        if self._cid is not None:
            p.removeConstraint(self._cid, physicsClientId=c)
        kind = p.JOINT_PRISMATIC if sliding else p.JOINT_FIXED
        self._cid = p.createConstraint(
            self.robot_body, -1, self.held.body, -1, kind, [0, 0, 1],
            parentFramePosition=self._pivot.tolist(), childFramePosition=[0, 0, 0],
            parentFrameOrientation=[0, 0, 0, 1], childFrameOrientation=self._child_orn,
            physicsClientId=c)
        self._sliding = sliding
        if self.height:
            p.changeConstraint(self._cid, jointChildPivot=(self._down_axis * self.height).tolist(),
                               maxForce=self._max_force(), physicsClientId=c)
        else:
            p.changeConstraint(self._cid, maxForce=self._max_force(), physicsClientId=c)

    def seize(self, obj: ObjectBody) -> None:
        """Hold `obj` from where it is now, whatever the command (restoring a world snapshot:
        set `height` first; the object is taken as raised by it)."""
        self._grasp(obj, lifted_by=self.height)

    def release(self) -> ObjectBody | None:
        """Let go of the held object (if any); the gripper stays closed. Returns the object."""
        obj = self.held
        if self._cid is not None:
            p.removeConstraint(self._cid, physicsClientId=self.client)
        self._cid = None
        self._sliding = False
        self.held = None
        if obj is not None:
            self.state = "closed"
        return obj

    # ------------------------------------------------------------------ per substep / tick

    def substep(self, dt: float) -> None:
        """Move the lift one physics substep towards its target."""
        target = LIFT_HEIGHT if self.lift_target else 0.0
        if self.height == target:
            return
        step = LIFT_SPEED * dt
        self.height = min(target, self.height + step) if target > self.height else max(
            target, self.height - step)
        if self._cid is not None:
            # the child pivot is in the object's frame: moving it by -h along the chassis'
            # down axis puts the object h higher relative to the chassis
            p.changeConstraint(self._cid, jointChildPivot=(self._down_axis * self.height).tolist(),
                               maxForce=self._max_force(), physicsClientId=self.client)
            if self.height == 0.0 and self.sliding and not self._sliding:
                self._constrain(sliding=True)  # lowered again: back on the floor

    def slipped(self, robot_pos: np.ndarray, robot_rot: np.ndarray, obj_pos: np.ndarray) -> bool:
        """Whether the held object is further than SLIP_TOLERANCE from where the jaws hold it."""
        if self.held is None:
            return False
        expected = robot_pos + robot_rot @ (self._pivot + np.array([0.0, 0.0, self.height]))
        return bool(math.dist(expected, obj_pos) > SLIP_TOLERANCE)
