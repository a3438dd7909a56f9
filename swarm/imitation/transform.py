"""Seeing with the demonstrator's eyes (§8.3, Eq. 8.3–8.8).

The imitator I perceives a demonstrator D at position v_D^I = (x, y, z) with orientation
theta_D^I = (alpha, beta, gamma) (roll about x, pitch about y, yaw about z), all in I's frame. Every
positional item of I's raw perception is mapped into D's frame by M_{I->D} (Eq. 8.5, 8.6); D's own
entry is replaced by the imitator as D would see it; the robot's own preprocessing Upsilon_s then
gives the state D perceived (Eq. 8.7, 8.8; `swarm.robot.preprocess` holds Upsilon_s).

Where the thesis is ambiguous, our choice:
- Eq. 8.5 prints M_{D->I} = R_x R_y R_z T. Applied to a point p^D that is R (p^D + v): the
  translation is rotated too, which is right only if v were given in D's axes. v_D^I is D's
  position in I's frame (that is what I perceives), so we compose M_{D->I} = T R_x R_y R_z
  (p^I = R p^D + v) and M_{I->D} = its inverse, R^T (p^I - v). The tests check both against
  hand-computed poses.
- The coplanar case (z = alpha = beta = 0, §8.3) is a fast path: a 2-D rotation by -gamma. A
  perceived robot has yaw only (alpha = beta = 0), so `demonstrator_view` always takes it, with
  z shifted by D's height (exact: R_x = R_y = E); the full matrices serve other poses.
- Orientations of items (yaw of objects and robots) are carried over as relative yaw
  (yaw^D = yaw^I - gamma), which is exact in the coplanar case; our world's robots drive on a flat
  floor, so their perceived pose has yaw only.

Pure numpy: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from swarm.protocol import Perception, SeenBase, SeenObject, SeenRobot, SelfState


def rotation_x(alpha: float) -> np.ndarray:
    """R_x of Eq. 8.3 (homogeneous, 4 x 4)."""
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=float)


def rotation_y(beta: float) -> np.ndarray:
    """R_y of Eq. 8.3 (homogeneous, 4 x 4)."""
    c, s = math.cos(beta), math.sin(beta)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=float)


def rotation_z(gamma: float) -> np.ndarray:
    """R_z of Eq. 8.3 (homogeneous, 4 x 4)."""
    c, s = math.cos(gamma), math.sin(gamma)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)


def translation(x: float, y: float, z: float) -> np.ndarray:
    """T of Eq. 8.4 (homogeneous, 4 x 4)."""
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def demonstrator_to_imitator(position: tuple[float, float, float],
                             orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """M_{D->I}: D's coordinates to I's, for D at `position` with `orientation` (alpha, beta,
    gamma) in I's frame (Eq. 8.3, 8.4; composed T R_x R_y R_z, see the module docstring)."""
    alpha, beta, gamma = orientation
    return translation(*position) @ rotation_x(alpha) @ rotation_y(beta) @ rotation_z(gamma)


def imitator_to_demonstrator(position: tuple[float, float, float],
                             orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """M_{I->D} of Eq. 8.5: the inverse of M_{D->I}, in closed form (R^T, -R^T v)."""
    m = demonstrator_to_imitator(position, orientation)
    r_t = m[:3, :3].T
    out = np.eye(4)
    out[:3, :3] = r_t
    out[:3, 3] = -r_t @ m[:3, 3]
    return out


def apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Eq. 8.6 for many points at once: (n, 3) points -> (n, 3), via homogeneous coordinates."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts @ matrix[:3, :3].T + matrix[:3, 3]


def coplanar(points_xy: np.ndarray, position_xy: tuple[float, float], gamma: float) -> np.ndarray:
    """The coplanar fast path of Eq. 8.6 (z = alpha = beta = 0): (n, 2) points in I's frame to D's."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    c, s = math.cos(gamma), math.sin(gamma)
    dx, dy = pts[:, 0] - position_xy[0], pts[:, 1] - position_xy[1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def demonstrator_view(p: Perception, demonstrator: SeenRobot, imitator_id: str = "",
                      imitator_led: float = 0.0, self_state: SelfState | None = None,
                      sensor_range: float | None = None, fov_deg: float = 360.0) -> Perception:
    """I^D of Eq. 8.7: the imitator's raw perception `p` as the demonstrator would have had it.

    Objects, bases and the other robots move into D's frame; D's own entry is replaced by the
    imitator (id `imitator_id`, pose as seen from D, LED `imitator_led`). What I did not perceive
    is absent from D's view too. `self_state` is D's body state as far as the caller could infer it
    (default: standing, gripper open, holding nothing). Every position goes through the same
    coplanar transform (`coplanar`'s arithmetic, on plain floats). With `sensor_range`, the view
    is `within_sensor(view, sensor_range, fov_deg)`, the same items by the same test, built
    without the ones cut (the imitator derives every frame a recognition reads this way)."""
    d = demonstrator
    others = [r for r in p.robots if r.id != d.id]
    n_o, n_b = len(p.objects), len(p.bases)
    pts = [*((o.x, o.y, o.z) for o in p.objects), *((b.x, b.y, 0.0) for b in p.bases),
           *((r.x, r.y, r.z) for r in others), (0.0, 0.0, 0.0)]
    # the last row is (0, 0, 0): the imitator itself. A perceived robot has yaw only
    # (alpha = beta = 0), so R_x = R_y = E and Eq. 8.6 is the 2-D rotation plus a shift in z:
    # exact, whatever D's height. `coplanar`'s products and sums, in plain floats: the same
    # IEEE operations in the same order, bit for bit (a test), without numpy's cost on ~20 points
    c, s = math.cos(d.yaw), math.sin(d.yaw)
    rows = [(c * (x - d.x) + s * (y - d.y), -s * (x - d.x) + c * (y - d.y), z - d.z)
            for x, y, z in pts]
    if sensor_range is None:
        keep = [True] * len(rows)
    else:
        seen = _sensor_test(sensor_range, fov_deg)
        keep = [seen(x, y, True) for x, y, _ in rows[:n_o]]
        keep += [seen(x, y, False) for x, y, _ in rows[n_o:n_o + n_b]]
        keep += [seen(x, y, True) for x, y, _ in rows[n_o + n_b:]]
    objects = tuple(SeenObject(o.id, o.shape, o.width, o.height, o.mass, o.friction, x, y, z,
                               _wrap(o.yaw - d.yaw))
                    for o, (x, y, z), k in zip(p.objects, rows[:n_o], keep) if k)
    bases = tuple(SeenBase(b.id, x, y, b.radius)
                  for b, (x, y, _), k in zip(p.bases, rows[n_o:n_o + n_b], keep[n_o:]) if k)
    robots = [SeenRobot(r.id, x, y, z, _wrap(r.yaw - d.yaw), r.led)
              for r, (x, y, z), k in zip(others, rows[n_o + n_b:-1], keep[n_o + n_b:]) if k]
    me = rows[-1]
    if keep[-1]:
        robots.append(SeenRobot(imitator_id, me[0], me[1], me[2], _wrap(-d.yaw), imitator_led))
    state = self_state or SelfState(v=0.0, w=0.0, gripper="open", lifted=False, bumper=False)
    return Perception(tick=p.tick, t=p.t, self_state=state, objects=objects, bases=bases,
                      robots=tuple(robots), events=())


def _sensor_test(sensor_range: float, fov_deg: float) -> Callable[[float, float, bool], bool]:
    """seen(x, y, fov): whether a point of D's view is within range (and, with `fov`, the field
    of view): the test of `within_sensor`."""
    half = math.radians(fov_deg) / 2

    def seen(x: float, y: float, fov: bool) -> bool:
        in_fov = not fov or fov_deg >= 360 or abs(math.atan2(y, x)) <= half
        return in_fov and math.hypot(x, y) <= sensor_range

    return seen


def within_sensor(view: Perception, sensor_range: float, fov_deg: float) -> Perception:
    """D's view cut to what D could perceive, judged by the imitator's own sensor: objects and
    robots within `sensor_range` and the field of view; bases within range (as the world shows
    them)."""
    seen = _sensor_test(sensor_range, fov_deg)
    return Perception(view.tick, view.t, view.self_state,
                      tuple(o for o in view.objects if seen(o.x, o.y, True)),
                      tuple(b for b in view.bases if seen(b.x, b.y, False)),
                      tuple(r for r in view.robots if seen(r.x, r.y, True)), view.events)


def held_object(view: Perception, front: float, depth: float, half_span: float) -> int:
    """Id of the object between the demonstrator's jaws in its own view, -1 if none.

    The "geometry" reading of `ImitationConfig.held` (the default reads the jaws the world
    shows): the imitator judges it with its own body's geometry (front of chassis, jaw depth,
    half span), the zone its jaws seize from, among the objects it sees. Its own
    "approach object" closes them only once the object is deeper in (80 % of the depth, clear
    of the jaws) and the LED shows the collection a few ticks later, so a demonstrator counts as
    holding a little before it does (0.2-0.6 s in ch8_three_bases); the votes of skills that need
    an empty gripper stop there (`Imitator.understand`)."""
    for o in view.objects:
        if front <= o.x <= front + depth and abs(o.y) < half_span:
            return o.id
    return -1

