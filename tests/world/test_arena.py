"""Free places and object expansion (world.arena)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.config import ObjectConfig, from_dict
from world.arena import PLACE_MARGIN, expand_objects, free_place, initial_places
from world.body import geometry


def test_free_place_avoids_discs_bases_and_walls():
    rng = np.random.default_rng(1)
    occupied = np.array([[0.0, 0.0, 1.5], [1.5, 1.5, 0.4]])
    bases = np.array([[-1.5, -1.5, 0.4]])
    for _ in range(200):
        x, y = free_place(rng, (4.0, 4.0), 0.1, occupied, bases)
        assert abs(x) <= 2.0 - 0.1 and abs(y) <= 2.0 - 0.1
        d = np.hypot(occupied[:, 0] - x, occupied[:, 1] - y) - occupied[:, 2] - 0.1
        assert d.min() >= PLACE_MARGIN
        assert np.hypot(x + 1.5, y + 1.5) >= 0.4 + 0.1 + PLACE_MARGIN


def test_free_place_may_use_bases_for_robots():
    bases = np.array([[0.0, 0.0, 5.0]])  # the base covers the whole arena
    x, y = free_place(np.random.default_rng(0), (4.0, 4.0), 0.2, np.zeros((0, 3)), bases,
                      avoid_bases=False)
    assert abs(x) < 2 and abs(y) < 2


def test_free_place_is_deterministic_per_seed():
    a = [free_place(np.random.default_rng(7), (6, 6), 0.2, np.zeros((0, 3)), np.zeros((0, 3)))
         for _ in range(2)]
    b = free_place(np.random.default_rng(8), (6, 6), 0.2, np.zeros((0, 3)), np.zeros((0, 3)))
    assert a[0] == a[1] and a[0] != b


def test_expand_objects_keeps_config_order():
    objs = expand_objects([ObjectConfig(shape="cube", count=2), ObjectConfig(shape="sphere")])
    assert [o.shape for o in objs] == ["cube", "cube", "sphere"]


def test_what_does_not_fit_is_named_with_the_arena_size():
    with pytest.raises(ValueError, match=r"robot 'r1' does not fit an arena of 0\.7 x 2 m: .*"
                                         r"radius 0\.39 m"):
        free_place(np.random.default_rng(0), (0.7, 2.0), 0.39, np.zeros((0, 3)), np.zeros((0, 3)),
                   what="robot 'r1'")
    sc = from_dict({"world": {"arena": {"size": [1.2, 1.2]},
                              "objects": [{"shape": "cube", "width": 1.0}]},
                    "robots": [{"id": "r1", "position": [0.0, 0.0]}]})
    with pytest.raises(ValueError, match=r"object 0 \(cube, width 1 m\) does not fit an arena "
                                         r"of 1\.2 x 1\.2 m.*make world.arena.size larger"):
        initial_places(sc, np.random.default_rng(0), np.zeros((0, 3)))


def test_free_place_keeps_to_its_region():
    rng = np.random.default_rng(3)
    region = ((-1.0, -2.0), (0.5, -1.0))
    for _ in range(200):
        x, y = free_place(rng, (6.0, 6.0), 0.1, np.zeros((0, 3)), np.zeros((0, 3)), region=region)
        assert -1.0 <= x <= 0.5 and -2.0 <= y <= -1.0


def test_region_outside_the_walls_is_a_clear_error():
    with pytest.raises(ValueError, match="leaves no room"):
        free_place(np.random.default_rng(0), (4.0, 4.0), 0.2, np.zeros((0, 3)), np.zeros((0, 3)),
                   what="object 0", region=((1.9, 1.9), (2.0, 2.0)))


def test_initial_places_use_the_object_region():
    sc = from_dict({"robots": [{"id": "r1", "position": [0.0, 2.0]}],
                           "world": {"objects": [{"count": 20, "region": [[-2.0, -3.0],
                                                                           [2.0, -1.0]]}]}})
    _, objects = initial_places(sc, np.random.default_rng(0), np.zeros((0, 3)))
    assert all(-2.0 <= x <= 2.0 and -3.0 <= y <= -1.0 for x, y, _ in objects)


def test_robots_start_in_their_region():
    sc = from_dict({"robots": [{"id": "r", "count": 6, "region": [[-2.0, -2.5], [2.0, -0.5]]},
                               {"id": "q", "position": [0.0, 2.0]}]})
    for seed in range(5):
        robots, _ = initial_places(sc, np.random.default_rng(seed), np.zeros((0, 3)))
        assert all(-2.0 <= x <= 2.0 and -2.5 <= y <= -0.5 for x, y, _ in robots[:6])


@pytest.mark.parametrize("configured", [None, 0.0, 0.8])
def test_random_objects_leave_a_robot_room_at_the_walls(configured):
    # an object 5 cm from a wall cannot be taken with a gripper (it ended ch7 runs at 13 pushes):
    # by default random objects keep the largest robot's footprint (+ margin) from every wall
    world = {"arena": {"size": [3.0, 3.0]}, "objects": [{"count": 12, "width": 0.12}]}
    if configured is not None:
        world["object_wall_clearance"] = configured
    sc = from_dict({"robots": [{"id": "r1", "position": [0.0, 0.0]}], "world": world})
    foot = geometry(sc.robots[0].morphology, sc.world.arena.floor_friction).footprint
    want = foot + PLACE_MARGIN if configured is None else max(configured, 0.06 + PLACE_MARGIN)
    near = []
    for seed in range(20):
        _, objects = initial_places(sc, np.random.default_rng(seed), np.zeros((0, 3)))
        near.append(min(1.5 - max(abs(x), abs(y)) for x, y, _ in objects))
    assert min(near) >= want - 1e-9
    assert min(near) < want + 0.1  # the bound is reached, not far inside


def test_a_clearance_the_arena_cannot_hold_is_named():
    sc = from_dict({"robots": [{"id": "r1", "position": [0.0, 0.0]}],
                    "world": {"arena": {"size": [1.5, 1.5]}, "object_wall_clearance": 0.8,
                              "objects": [{"width": 0.12}]}})
    with pytest.raises(ValueError, match=r"object 0 .*at least 0\.80 m from the walls "
                                         r"\(world\.object_wall_clearance"):
        initial_places(sc, np.random.default_rng(0), np.zeros((0, 3)))
