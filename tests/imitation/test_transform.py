"""Frame transforms into the demonstrator's view (§8.3, Eq. 8.3–8.8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.imitation.transform import (
    apply,
    coplanar,
    demonstrator_to_imitator,
    demonstrator_view,
    held_object,
    imitator_to_demonstrator,
)
from swarm.protocol import Perception, SeenBase, SeenObject, SeenRobot, SelfState


def _obj(i: int, x: float, y: float, z: float = 0.09, yaw: float = 0.0) -> SeenObject:
    return SeenObject(i, "cylinder", 0.12, 0.18, 1.0, 0.6, x, y, z, yaw)


def test_coplanar_demonstrator_facing_left():
    """D 2 m ahead of I, turned 90 degrees left: a point 1 m beyond D's nose is (1, 0) for D, a
    point 1 m further along I's x is on D's right, and I itself is on D's left, 2 m away."""
    m = imitator_to_demonstrator((2.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2))
    got = apply(m, np.array([[2.0, 1.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(got, [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 2.0, 0.0]], atol=1e-12)


def test_pitched_demonstrator_looks_down():
    """Non-coplanar: D 0.5 m up, pitched by +90 degrees about y (R_y maps its x axis to -z): the
    point 1 m below it is straight ahead of it, and a point above I's x axis is behind it."""
    m = imitator_to_demonstrator((1.0, 0.0, 0.5), (0.0, math.pi / 2, 0.0))
    got = apply(m, np.array([[1.0, 0.0, -0.5], [1.0, 0.0, 1.5], [2.0, 0.0, 0.5]]))
    np.testing.assert_allclose(got, [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-12)


def test_rolled_demonstrator_sees_left_as_up():
    """Roll by +90 degrees about x maps D's y axis to I's +z: a point above D is on D's left."""
    m = imitator_to_demonstrator((0.0, 0.0, 0.0), (math.pi / 2, 0.0, 0.0))
    np.testing.assert_allclose(apply(m, np.array([[0.0, 0.0, 1.0]])), [[0.0, 1.0, 0.0]], atol=1e-12)


def test_full_transform_and_its_inverse():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pos, ori = tuple(rng.uniform(-3, 3, 3)), tuple(rng.uniform(-math.pi, math.pi, 3))
        fwd, back = demonstrator_to_imitator(pos, ori), imitator_to_demonstrator(pos, ori)
        np.testing.assert_allclose(fwd @ back, np.eye(4), atol=1e-12)
        np.testing.assert_allclose(back, np.linalg.inv(fwd), atol=1e-12)
        pts = rng.uniform(-5, 5, (7, 3))
        np.testing.assert_allclose(apply(fwd, apply(back, pts)), pts, atol=1e-12)
        # D's origin is where I sees it
        np.testing.assert_allclose(apply(fwd, np.zeros((1, 3)))[0], pos, atol=1e-12)


def test_coplanar_fast_path_matches_the_full_transform():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-4, 4, (50, 2))
    for gamma in (-2.5, 0.0, 0.7, math.pi):
        full = apply(imitator_to_demonstrator((1.5, -0.5, 0.0), (0.0, 0.0, gamma)),
                     np.column_stack([pts, np.zeros(len(pts))]))
        np.testing.assert_allclose(coplanar(pts, (1.5, -0.5), gamma), full[:, :2], atol=1e-12)


def _scene() -> tuple[Perception, SeenRobot]:
    d = SeenRobot("r2", 2.0, 0.0, 0.0, math.pi / 2, 0.7)
    p = Perception(tick=5, t=0.5, self_state=SelfState(0.1, 0.0, "open", False, False),
                   objects=(_obj(3, 2.0, 1.0, yaw=0.2),),
                   bases=(SeenBase("yellow", 3.0, 0.0, 0.5),),
                   robots=(d, SeenRobot("r3", 0.0, 1.0, 0.0, 0.0, 0.1)))
    return p, d


def test_demonstrator_view_moves_every_positional_item_and_swaps_the_demonstrator():
    p, d = _scene()
    v = demonstrator_view(p, d, imitator_id="r1", imitator_led=0.4)
    (o,) = v.objects
    assert (o.id, o.x, o.y, o.z) == pytest.approx((3, 1.0, 0.0, 0.09))
    assert o.yaw == pytest.approx(0.2 - math.pi / 2)
    (b,) = v.bases
    assert (b.id, b.x, b.y, b.radius) == pytest.approx(("yellow", 0.0, -1.0, 0.5))
    by_id = {r.id: r for r in v.robots}
    assert set(by_id) == {"r1", "r3"}, "D is replaced by the imitator; D never sees itself"
    me = by_id["r1"]
    assert (me.x, me.y, me.yaw, me.led) == pytest.approx((0.0, 2.0, -math.pi / 2, 0.4))
    r3 = by_id["r3"]
    assert (r3.x, r3.y, r3.led) == pytest.approx((1.0, 2.0, 0.1))
    assert (v.tick, v.t, v.events) == (5, 0.5, ())


def test_held_object_is_judged_with_the_imitators_own_gripper():
    p, d = _scene()
    v = demonstrator_view(p, d)
    assert held_object(v, front=0.9, depth=0.2, half_span=0.15) == 3
    assert held_object(v, front=0.22, depth=0.12, half_span=0.15) == -1


def test_the_demonstrators_view_is_cut_to_what_it_could_see():
    from swarm.imitation.transform import within_sensor

    p, d = _scene()
    v = demonstrator_view(p, d, imitator_id="r1")
    # the object is 1 m ahead of D, the base 1 m to its right, r3 at (1, 2), the imitator at (0, 2)
    narrow = within_sensor(v, sensor_range=1.5, fov_deg=90.0)
    assert [o.id for o in narrow.objects] == [3] and [b.id for b in narrow.bases] == ["yellow"]
    assert narrow.robots == ()
    short = within_sensor(v, sensor_range=0.5, fov_deg=360.0)
    assert short.objects == () and short.bases == ()
    assert within_sensor(v, 10.0, 360.0) == v


@pytest.mark.parametrize("seed", range(20))
def test_a_view_cut_as_it_is_built_is_the_view_cut_afterwards(seed):
    """demonstrator_view(..., sensor_range, fov_deg) equals within_sensor(demonstrator_view(...)),
    item for item and bit for bit, on random scenes (the imitator builds its frames this way)."""
    from swarm.imitation.transform import within_sensor

    rng = np.random.default_rng(seed)

    def xy():
        return float(rng.uniform(-6, 6)), float(rng.uniform(-6, 6))

    objects = tuple(SeenObject(i, "box", 0.1, 0.1, 0.2, 0.5, *xy(), 0.05, float(rng.uniform(-3, 3)))
                    for i in range(int(rng.integers(0, 15))))
    bases = tuple(SeenBase(f"b{i}", *xy(), 0.5) for i in range(int(rng.integers(0, 5))))
    robots = tuple(SeenRobot(f"r{i}", *xy(), 0.0, float(rng.uniform(-3, 3)), float(rng.uniform()))
                   for i in range(2, int(rng.integers(3, 9))))
    p = Perception(tick=5, t=0.5, self_state=SelfState(0.1, 0.0, "open", False, False),
                   objects=objects, bases=bases, robots=robots, events=())
    d = robots[0]
    rng_, fov = float(rng.uniform(0.5, 8)), float(rng.choice([60.0, 180.0, 270.0, 360.0]))
    cut = demonstrator_view(p, d, "r1", 0.3, sensor_range=rng_, fov_deg=fov)
    full = demonstrator_view(p, d, "r1", 0.3)
    assert cut == within_sensor(full, rng_, fov)
    # the positions are Eq. 8.6's coplanar transform (the vectorised `coplanar`), bit for bit
    items = [*full.objects, *full.bases, *full.robots]
    src = [*p.objects, *p.bases, *(r for r in p.robots if r.id != d.id)]
    want = coplanar(np.array([(o.x, o.y) for o in src] + [(0.0, 0.0)]).reshape(-1, 2), (d.x, d.y), d.yaw)
    assert [(o.x, o.y) for o in items] == [tuple(r) for r in want.tolist()]
