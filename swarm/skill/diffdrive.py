"""A small kinematic differential-drive robot among static objects: the skill layer's test bed.

Not a thesis section: the thesis runs its skill layer on real and simulated robots (§7.3); this
is the smallest world that produces the perception §6.1.3 expects, so the minimizer, the models
and the benchmark can be exercised without PyBullet. It is pure: no clock, no files, randomness
only from the Generator handed to `reset`.

Conventions (checked in tests/skill/test_diffdrive.py):

- the arena is the square [-half, half]^2 with half = `arena / 2`; walls clamp the position (the
  robot slides along them, its heading is kept);
- the heading theta is measured counter-clockwise from the +x axis;
- the motor command M = (v, w) lies in [-1, 1]^2 and is scaled by `max_speed` (m/s) and
  `max_turn` (rad/s); w > 0 turns left (counter-clockwise);
- the bearing of an object is counter-clockwise positive in (-pi, pi], 0 straight ahead, so an
  object ahead drifts to negative bearings when the robot turns left.

The perception is the factored form of §6.1.3, {(id_o, id_p): v}, with id_p in {"angle",
"distance"} for every object, e.g. {("object", "angle"): 0.3, ("object", "distance"): 1.2}.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

Percept = dict[tuple[str, str], float]


@dataclasses.dataclass(frozen=True)
class DiffDriveParams:
    """Geometry and dynamics of the test bed."""

    arena: float = 6.0
    """Side of the square arena (m), centred on the origin."""
    objects: tuple[tuple[str, float, float], ...] = (("object", 1.5, 1.0), ("yellow", -1.5, 2.0))
    """Static objects as (name, x, y) in metres."""
    max_speed: float = 0.5
    """Forward speed (m/s) at v = 1."""
    max_turn: float = 2.0
    """Turn rate (rad/s) at w = 1, counter-clockwise positive."""
    dt: float = 0.1
    """Length of one control tick (s)."""
    noise: float = 0.0
    """Standard deviation of Gaussian noise added to (v, w) each step, as a fraction of the limits."""
    clearance: float = 0.3
    """`reset` places the robot at least this far (m) from every object and wall."""
    response: float = math.inf
    """Largest change of (v, w) in one tick, in command units: inf is the kinematic robot; the
    world's force-limited wheels change the yaw rate by about 0.6 rad/s per 0.1 s tick of at most
    1.5 rad/s (measured), i.e. 0.4, so a reversal takes ~5 ticks."""


class DiffDrive:
    """A point robot with pose (x, y, theta); `reset(rng)` before the first `step`."""

    def __init__(self, params: DiffDriveParams | None = None) -> None:
        self.params = params or DiffDriveParams()
        self.names = tuple(name for name, _, _ in self.params.objects)
        self._objects = np.array([(x, y) for _, x, y in self.params.objects], dtype=float).reshape(-1, 2)
        self.pose = np.zeros(3)
        self.motion = np.zeros(2)
        """The current (v, w) in command units (lags the command when `response` is finite)."""
        self.bumped = False
        self._rng: np.random.Generator | None = None

    def reset(self, rng: np.random.Generator) -> Percept:
        """Place the robot at a random pose clear of walls and objects; keeps `rng` for the noise."""
        p = self.params
        half = p.arena / 2 - p.clearance
        while True:
            xy = rng.uniform(-half, half, 2)
            if len(self._objects) == 0 or np.min(np.hypot(*(self._objects - xy).T)) >= p.clearance:
                break
        self.pose = np.array([xy[0], xy[1], rng.uniform(-math.pi, math.pi)])
        self.motion = np.zeros(2)
        self.bumped = False
        self._rng = rng
        return self.percept()

    def place(self, x: float, y: float, theta: float) -> Percept:
        """Put the robot at a given pose (for tests and scripted scenes)."""
        self.pose = np.array([float(x), float(y), wrap_angle(float(theta))])
        self.motion = np.zeros(2)
        self.bumped = False
        return self.percept()

    def step(self, motor: np.ndarray) -> Percept:
        """Apply M = (v, w) in [-1, 1]^2 for one tick dt; returns the new perception.

        The pose is integrated along the arc at the mid-tick heading (exact for the heading,
        second order for the position); `bumped` says whether a wall clamped the position.
        """
        p = self.params
        v, w = np.clip(np.asarray(motor, dtype=float).reshape(2), -1.0, 1.0)
        if p.noise > 0.0:
            if self._rng is None:
                raise RuntimeError("DiffDrive.step with noise needs reset(rng) first")
            v, w = np.array([v, w]) + self._rng.normal(0.0, p.noise, 2)
        self.motion = self.motion + np.clip(np.array([v, w]) - self.motion, -p.response, p.response)
        v, w = self.motion
        speed, turn = v * p.max_speed, w * p.max_turn
        x, y, theta = self.pose
        mid = theta + 0.5 * turn * p.dt
        half = p.arena / 2
        nx, ny = x + speed * p.dt * math.cos(mid), y + speed * p.dt * math.sin(mid)
        cx, cy = min(max(nx, -half), half), min(max(ny, -half), half)
        self.bumped = (cx, cy) != (nx, ny)
        self.pose = np.array([cx, cy, wrap_angle(theta + turn * p.dt)])
        return self.percept()

    def percept(self) -> Percept:
        """{(object, "angle"): bearing in (-pi, pi], (object, "distance"): metres} (§6.1.3)."""
        x, y, theta = self.pose
        out: Percept = {}
        for name, (ox, oy) in zip(self.names, self._objects):
            out[(name, "angle")] = wrap_angle(math.atan2(oy - y, ox - x) - theta)
            out[(name, "distance")] = math.hypot(ox - x, oy - y)
        return out


    def own(self) -> dict[str, float]:
        """The robot's own measured motion (proprioception), as the world reports it: forward
        speed (m/s) and yaw rate (rad/s) under the names the skill layer's models take."""
        return {"self.v": float(self.motion[0] * self.params.max_speed),
                "self.w": float(self.motion[1] * self.params.max_turn)}


def wrap_angle(a: float) -> float:
    """The angle a mapped into (-pi, pi]."""
    r = math.remainder(a, 2 * math.pi)  # in [-pi, pi]
    return math.pi if r == -math.pi else r


def features(percept: Percept) -> dict[str, dict[str, float]]:
    """The factored perception regrouped per object: {object: {feature: value}}."""
    out: dict[str, dict[str, float]] = {}
    for (obj, feature), value in percept.items():
        out.setdefault(obj, {})[feature] = value
    return out
