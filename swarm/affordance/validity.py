"""Validity functions of the four affordances as state machines (§9.4 Eq. 9.2, §9.7.1.2, Fig. 9.12).

Valid_j(I_m(t), o, R) in {T, F, ⊥}: whether object o offered robot R affordance Lambda_j, judged
by robot m from its own perception, for R = m as well as for every robot m watches. Every machine
is a list of preconditions and a final check (§9.4): a precondition that fails gives ⊥ ("could not
be tested", not to be confused with "cannot"), the final check T or F.

Fig. 9.12 draws the machines but the text gives only the definitions of §9.7.1.2, so the states
and thresholds are ours (`ValidityConfig`):
- seizable — "reach the object, position it in its gripper, and close the gripper with the
  object in it": when R's gripper closes, o must be the one object in R's gripper zone (ahead of
  R, within `zone_depth` of its centre and `zone_half_width` of its axis); closing with o near
  but beside the zone is ⊥. Final: within `seize_seconds` the jaws hold an object (T) or close
  on nothing (F); opened again first: ⊥.
- liftable — "can be gripped ... when lifting the gripper with the object in it, it stays fixed
  to the gripper and is also lifted": precondition R holds o (in its zone) and raises the
  gripper; final: o's centre rises `lift_height` above its resting height within
  `lift_seconds` (T), else F; the gripper opened during the test, or raised at o without
  holding it: ⊥.
- pushable — "when the robot bumps against the object and continues to move forward, the
  object is pushed forward": preconditions R came forward (`approach_distance` within
  `approach_seconds`) with its gripper open until o was in its zone, and keeps its gripper
  open; final: o moves `push_distance` along R's heading (T), or R stands still against it for
  `stall_seconds` touching it (F: it could not push it; `contact_depth`). R stopping short of
  o, backing off (`approach_distance` behind its farthest advance) or o leaving the zone
  unmoved: ⊥. The zone is deep enough for the longest
  gripper, so a test may start before R touches o; R still closing in is not a stall.
  An observer cannot tell a stalled robot from one that chose to stop; a stop in contact
  counts as "could not push" (our reading of "continues to move forward").
- Every machine reads its first sighting of a pair only to learn the gripper's state: a robot
  that comes into view with its jaws already closed has not just closed them.
- pullable — "while the robot is driving backwards having previously gripped an object, the
  object stays within the gripper": precondition R holds o and drives backwards (from 1 cm,
  `START_BACK`); final: R gets `pull_distance` back with o still held at the same place
  in its jaws (within `hold_tolerance`) (T), or o is lost on the way (F); R stops reversing or
  opens the gripper first, or drives back from o with its jaws closed on nothing: ⊥.

The machines read `Sighting`s: R's pose and o's position in one fixed frame (the observer's
odometry, `Odometry`), R's visible gripper state and o's known resting height. Pure: no clock,
the times are the perceptions'.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from swarm.params import Params, param

AFFORDANCE_NAMES = ("seizable", "liftable", "pushable", "pullable")

PENDING = object()
"""What `update` returns while the test is not decided."""


@dataclass(frozen=True)
class ValidityConfig(Params, key="affordance.validity"):
    """Thresholds of the validity machines (ours, module docstring)."""

    zone_depth: float = param(0.6, lo=0.05, hi=5.0)
    """o's centre at most this far ahead of R's centre (m) is in R's gripper zone (chassis half
    length 0.22 + the longest gripper of Tab. 9.2, 0.2, + an object radius up to 0.12, + margin)."""
    zone_half_width: float = param(0.15, lo=0.01, hi=2.0)
    """... and at most this far from R's axis (m)."""
    near: float = param(1.0, lo=0.1, hi=10.0)
    """Closing the gripper with o nearer than this but outside the zone is a failed precondition."""
    seize_seconds: float = param(0.5, lo=0.0, hi=60.0)
    """After the gripper closes, the time for it to report holding."""
    lift_height: float = param(0.03, lo=0.001, hi=1.0)
    """How far o's centre must rise above its resting height (m) to be lifted."""
    lift_seconds: float = param(2.0, lo=0.1, hi=60.0)
    approach_distance: float = param(0.05, lo=0.001, hi=5.0)
    """Forward (pushing) or backward (pulling) motion that starts a test (m)."""
    approach_seconds: float = param(2.0, lo=0.1, hi=60.0)
    push_distance: float = param(0.1, lo=0.01, hi=5.0)
    """o's motion along R's heading that makes it pushable (m)."""
    stall_seconds: float = param(1.5, lo=0.1, hi=60.0)
    """R moving less than `stall_distance` for this long in contact: it could not push."""
    stall_distance: float = param(0.02, lo=0.0, hi=1.0)
    contact_depth: float = param(0.45, lo=0.05, hi=5.0)
    """A stall means "cannot push" only with o's near edge at most this far ahead of R's centre
    (m): touching (chassis half length 0.22 + the longest gripper, 0.2, + margin); a robot that
    stops short of o did not test it (⊥)."""
    pull_distance: float = param(0.3, lo=0.01, hi=10.0)
    """How far R must drive backwards with o in its jaws for o to be pullable (m)."""
    hold_tolerance: float = param(0.05, lo=0.001, hi=1.0)
    """How far o may move in R's frame and still count as held (m)."""
    timeout: float = param(15.0, lo=1.0, hi=600.0)
    """A started test that is not decided within this time is ⊥."""


@dataclass(frozen=True)
class Sighting:
    """R and o at one tick, in the observer's fixed frame."""

    t: float
    x: float
    y: float
    yaw: float
    gripper: str
    lifted: bool
    ox: float
    oy: float
    oz: float
    rest_z: float
    """o's centre height when it rests on the floor (from its known shape and size)."""
    sole: bool = True
    """Whether o is the only object in R's gripper zone (the observer knows the others)."""
    radius: float = 0.0
    """o's half width (known), for the contact test of pushing."""

    def rel(self) -> tuple[float, float]:
        """o in R's frame: (ahead, left)."""
        dx, dy = self.ox - self.x, self.oy - self.y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * dx + s * dy, -s * dx + c * dy

    def in_zone(self, cfg: ValidityConfig) -> bool:
        fx, fy = self.rel()
        return 0.0 < fx <= cfg.zone_depth and abs(fy) <= cfg.zone_half_width

    def near(self, cfg: ValidityConfig) -> bool:
        return math.hypot(self.ox - self.x, self.oy - self.y) <= cfg.near


def _along(s: Sighting, x0: float, y0: float, yaw0: float) -> float:
    """R's displacement since (x0, y0) along the heading yaw0 (m, forward positive)."""
    return (s.x - x0) * math.cos(yaw0) + (s.y - y0) * math.sin(yaw0)


class Machine:
    """One test of one affordance for one (R, o) pair; `update` returns T / F / None (⊥) once
    decided, else PENDING, and the machine starts over."""

    name = ""

    def __init__(self, config: ValidityConfig) -> None:
        self.cfg = config
        self.reset()

    def reset(self) -> None:
        self.state = "wait"
        self.t0 = 0.0

    def update(self, s: Sighting):
        out = self._step(s)
        if out is PENDING and self.state != "wait" and s.t - self.t0 > self.cfg.timeout:
            out = None
        if out is not PENDING:
            self.reset()
        return out

    def _step(self, s: Sighting):  # pragma: no cover - abstract
        raise NotImplementedError


class Seizable(Machine):
    name = "seizable"

    def __init__(self, config: ValidityConfig) -> None:
        self._prev: str | None = None  # the gripper's state at the previous tick, kept across tests
        super().__init__(config)

    def _step(self, s: Sighting):
        prev, self._prev = self._prev, s.gripper
        if prev is None:
            return PENDING  # first sighting (module docstring)
        if self.state == "wait":
            if prev == "open" and s.gripper != "open":
                if s.in_zone(self.cfg) and s.sole:
                    self.state, self.t0 = "closing", s.t
                    return True if s.gripper == "holding" else PENDING
                if s.near(self.cfg):
                    return None  # closed beside it: not positioned in the gripper
            return PENDING
        if s.gripper == "holding":
            return True
        if s.gripper == "open":
            return None
        return False if s.t - self.t0 >= self.cfg.seize_seconds else PENDING


class _Held(Machine):
    """Base of the tests that start with R holding o in its zone."""

    def _holding(self, s: Sighting) -> bool:
        return s.gripper == "holding" and s.in_zone(self.cfg) and s.sole


class Liftable(_Held):
    name = "liftable"

    def __init__(self, config: ValidityConfig) -> None:
        self._was_lifted: bool | None = None  # kept across tests; None before the first sighting
        super().__init__(config)

    def _step(self, s: Sighting):
        first = self._was_lifted is None
        raised = s.lifted and self._was_lifted is False
        self._was_lifted = s.lifted
        if first:
            return PENDING
        if self.state == "wait":
            if self._holding(s) and not s.lifted:
                self.state, self.t0 = "held", s.t
            elif raised and s.gripper != "holding" and s.in_zone(self.cfg) and s.sole:
                return None  # raised the gripper at o without holding it
            return PENDING
        if self.state == "held":
            if s.gripper == "open" or not s.in_zone(self.cfg):
                self.reset()  # released or carried off before any lift: no test
                return PENDING
            if s.lifted:
                self.state, self.t0 = "lifting", s.t
            else:
                self.t0 = s.t  # holding without lifting is not a test yet
                return PENDING
        if s.oz >= s.rest_z + self.cfg.lift_height:
            return True
        if s.gripper == "open":
            return None
        return False if s.t - self.t0 >= self.cfg.lift_seconds else PENDING


START_BACK = 0.01
"""Backward motion (m) with o held from which a pull is under way: an object lost after it was lost
to the pull (a weak grip loses a heavy object within the first centimetres)."""


class Pullable(_Held):
    name = "pullable"

    def __init__(self, config: ValidityConfig) -> None:
        self._told: bool | None = None  # a closed-on-nothing pull was reported for this closing
        super().__init__(config)

    def reset(self) -> None:
        super().reset()
        self._anchor = (0.0, 0.0, 0.0, 0.0, 0.0)  # x, y, yaw, rel x, rel y
        self._back = 0.0
        self._empty: tuple[float, float, float] | None = None  # where the jaws closed on nothing

    def _step(self, s: Sighting):
        if self._told is None:  # first sighting: jaws already closed are not a new closing
            self._told = s.gripper != "open"
            return PENDING
        if self.state == "wait":
            if self._holding(s):
                self.state, self.t0 = "held", s.t
                self._anchor = (s.x, s.y, s.yaw, *s.rel())
                self._empty = None
            elif s.gripper == "closed" and s.in_zone(self.cfg) and s.sole and not self._told:
                if self._empty is None:
                    self._empty = (s.x, s.y, s.yaw)
                elif -_along(s, *self._empty) >= self.cfg.approach_distance:
                    self._told = True  # once per closing of the jaws
                    return None  # drove backwards at o with the jaws closed on nothing
            else:
                self._empty = None
                self._told = self._told and s.gripper != "open"
            return PENDING
        x0, y0, yaw0, rx, ry = self._anchor
        moved = _along(s, x0, y0, yaw0)
        if self.state == "held":
            if s.gripper != "holding":
                self.reset()
                return PENDING
            turned = abs(math.remainder(s.yaw - yaw0, math.tau))
            if moved >= self.cfg.approach_distance or turned > 0.3:
                self.t0 = s.t  # carried forward or turned: re-anchor, not a pull
                self._anchor = (s.x, s.y, s.yaw, *s.rel())
            elif -moved >= START_BACK:
                self.state = "pulling"
            else:
                self.t0 = s.t
            return PENDING
        self._back = max(self._back, -moved)
        if s.gripper == "open":
            return None
        fx, fy = s.rel()
        if s.gripper != "holding" or math.hypot(fx - rx, fy - ry) > self.cfg.hold_tolerance:
            return False
        if -moved >= self.cfg.pull_distance:
            return True
        if self._back + moved >= self.cfg.approach_distance:
            return None  # drove forward again before the pull was long enough
        return PENDING


class Pushable(Machine):
    name = "pushable"

    def reset(self) -> None:
        super().reset()
        self._trail: deque[tuple[float, float, float]] = deque()
        self._start = (0.0, 0.0, 0.0, 0.0, 0.0)  # R x, y, yaw, o x, o y
        self._max = 0.0  # R's farthest advance since contact

    def _advance(self, s: Sighting, seconds: float) -> float:
        """R's forward motion over the last `seconds` (m)."""
        while self._trail and s.t - self._trail[0][0] > seconds:
            self._trail.popleft()
        t0, x0, y0 = self._trail[0] if self._trail else (s.t, s.x, s.y)
        return _along(s, x0, y0, s.yaw)

    def _step(self, s: Sighting):
        cfg = self.cfg
        if self.state == "wait":
            self._trail.append((s.t, s.x, s.y))
            while s.t - self._trail[0][0] > cfg.approach_seconds:
                self._trail.popleft()
            if (s.gripper == "open" and s.in_zone(cfg) and s.sole
                    and self._advance(s, cfg.approach_seconds) >= cfg.approach_distance):
                self.state, self.t0 = "contact", s.t
                self._start = (s.x, s.y, s.yaw, s.ox, s.oy)
                self._trail = deque([(s.t, s.x, s.y)])
            return PENDING
        x0, y0, yaw0, ox0, oy0 = self._start
        pushed = (s.ox - ox0) * math.cos(yaw0) + (s.oy - oy0) * math.sin(yaw0)
        if s.gripper != "open":
            return None  # it gripped the object: not a push
        if pushed >= cfg.push_distance:
            return True
        ahead = _along(s, x0, y0, yaw0)
        self._max = max(self._max, ahead)
        if not s.in_zone(cfg) or ahead <= self._max - cfg.approach_distance:
            return None  # turned away or backed off: it did not continue forward
        self._trail.append((s.t, s.x, s.y))
        if (s.t - self.t0 >= cfg.stall_seconds - 1e-9
                and self._advance(s, cfg.stall_seconds) < cfg.stall_distance):
            # stopped against it: cannot push; stopped short of it: no test
            return False if s.rel()[0] - s.radius <= cfg.contact_depth else None
        return PENDING


MACHINES = {m.name: m for m in (Seizable, Liftable, Pushable, Pullable)}
