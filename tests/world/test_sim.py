"""The Simulation (world.sim): rules, freezing, outputs, and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.protocol import Command
from world import Simulation

FRONT = 0.22
BASE = {"id": "y", "position": [1.5, 0.0], "radius": 0.5}


def _pusher_scene(make_sim, **world):
    # robot "a" idles in a corner; robot "b" has a cylinder in its jaws and faces the base
    return make_sim([{"id": "a", "position": [-3, -3], "yaw": 0.0},
                     {"id": "b", "position": [0, 0], "yaw": 0.0}],
                    objects=[{"shape": "cylinder", "width": 0.12, "mass": 1.0,
                              "position": [FRONT + 0.07, 0.0]}],
                    bases=[BASE], **world)


def test_pushed_object_is_delivered_by_the_pusher_and_respawns(make_sim, drive):
    sim = _pusher_scene(make_sim)
    ev = drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0))})
    kinds = [(e.kind, e.robot, e.object, e.base) for e in ev]
    assert kinds == [("delivered", "b", 0, "y"), ("respawned", "", 0, "")]
    delivered, respawned = ev
    assert delivered.tick == respawned.tick > 0
    assert delivered.t == pytest.approx(delivered.tick * 0.1) and delivered.wall == 0.0
    assert delivered.detail == {"value": 100.0}
    # respawned inside the walls, outside the base, where the event says
    o = sim.truth().objects[0]
    assert (o.x, o.y) == pytest.approx((respawned.detail["x"], respawned.detail["y"]), abs=0.01)
    assert math.hypot(o.x - 1.5, o.y) > 0.5 + 0.06 and abs(o.x) < 4 and abs(o.y) < 4
    # the pusher perceives its delivery once; the other robot does not
    first = sim.perceptions()
    assert [e.kind for e in first["b"].events] == ["delivered"] and first["a"].events == ()
    assert sim.perceptions()["b"].events == ()


def test_a_respawned_object_leaves_a_robot_room_at_the_walls(make_sim, drive):
    # respawns keep the largest robot's footprint (+ margin) from every wall, so that it can be
    # taken again (world.object_wall_clearance); in a 3 x 3 m arena a respawn without it lands
    # in that band 4 times in 10
    from world.arena import PLACE_MARGIN

    near = []
    for seed in range(8):
        sim = make_sim([{"id": "b", "position": [-0.6, 0.0], "yaw": 0.0}],
                       objects=[{"shape": "cylinder", "width": 0.12, "mass": 1.0,
                                 "position": [-0.6 + FRONT + 0.07, 0.0]}],
                       bases=[{"id": "y", "position": [0.4, 0.0], "radius": 0.3}],
                       seed=seed, arena={"size": [3.0, 3.0]})
        ev = drive(sim, 60, {"b": Command(0, motor=(1.0, 0.0))})
        assert "respawned" in [e.kind for e in ev]
        o = sim.truth().objects[0]
        near.append(1.5 - max(abs(o.x), abs(o.y)))
        foot = sim._robots[0].geom.footprint
    assert min(near) >= foot + PLACE_MARGIN - 0.01


def test_an_object_left_at_a_wall_is_put_back_after_wall_reset_seconds(make_sim, drive):
    # world.wall_reset_seconds: an object lying (not held) within the clearance of a wall for
    # that long gets a new free place, as an experimenter would put it back
    objects = [{"shape": "cylinder", "width": 0.12, "position": [2.85, 0.0]},
               {"shape": "cylinder", "width": 0.12, "position": [0.0, 1.0]}]
    robots = [{"id": "b", "position": [-1.0, -1.0], "yaw": 0.0}]
    sim = make_sim(robots, objects=objects, arena={"size": [6.0, 6.0]}, wall_reset_seconds=5.0)
    ev = drive(sim, 49)
    assert ev == []
    snap = sim.snapshot()
    ev = drive(sim, 1)
    assert [(e.kind, e.object, e.detail.get("from_wall")) for e in ev] == [("respawned", 0, 1.0)]
    o = sim.truth().objects[0]
    assert 3.0 - max(abs(o.x), abs(o.y)) >= sim._robots[0].geom.footprint + 0.05 - 0.01
    assert (o.x, o.y) == pytest.approx((ev[0].detail["x"], ev[0].detail["y"]), abs=0.01)
    assert drive(sim, 60) == []  # the object in the middle stays
    # the timer is part of the world's state: a restored world resets on the same tick
    sim.restore(snap)
    assert [e.kind for e in drive(sim, 1)] == ["respawned"]
    # off by default
    sim = make_sim(robots, objects=objects, arena={"size": [6.0, 6.0]})
    assert drive(sim, 100) == []
    # an object held in the jaws at a wall stays where it is
    sim = make_sim([{"id": "b", "position": [2.3, 0.0], "yaw": 0.0}],
                   objects=[{"shape": "cylinder", "width": 0.12, "position": [2.3 + FRONT + 0.07, 0.0]}],
                   arena={"size": [6.0, 6.0]}, wall_reset_seconds=5.0)
    ev = drive(sim, 100, {"b": Command(0, grip=True)})
    assert [e.kind for e in ev] == ["picked"] and sim.perceptions()["b"].self_state.holding == 0


def test_held_object_delivered_is_released(make_sim, drive):
    sim = _pusher_scene(make_sim)
    drive(sim, 1, {"b": Command(0, grip=True)})
    ev = drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0), grip=True)})
    assert [(e.kind, e.robot) for e in ev] == [("delivered", "b"), ("dropped", "b"),
                                               ("respawned", "")]
    me = sim.perceptions()["b"].self_state
    assert (me.gripper, me.holding) == ("closed", -1)


def test_without_respawn_an_object_is_delivered_once(make_sim, drive):
    sim = _pusher_scene(make_sim, respawn=False)
    ev = drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0))})
    assert [e.kind for e in ev] == ["delivered"]
    assert math.hypot(sim.truth().objects[0].x - 1.5, sim.truth().objects[0].y) < 0.5


def test_with_carried_deliveries_a_pushed_object_is_put_back_unrewarded(make_sim, drive):
    # world.deliveries = "carried" (§8.6: objects are transported): the push of the first test
    # delivers nothing, the object is put back at a free place; one carried in is delivered
    sim = _pusher_scene(make_sim, deliveries="carried")
    ev = drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0))})
    assert [(e.kind, e.robot, e.object, e.detail.get("pushed")) for e in ev] == [
        ("respawned", "", 0, 1.0)]
    o = sim.truth().objects[0]
    assert (o.x, o.y) == pytest.approx((ev[0].detail["x"], ev[0].detail["y"]), abs=0.01)
    assert math.hypot(o.x - 1.5, o.y) > 0.5 and sim.perceptions()["b"].events == ()
    sim = _pusher_scene(make_sim, deliveries="carried")
    drive(sim, 1, {"b": Command(0, grip=True)})
    ev = drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0), grip=True)})
    assert [(e.kind, e.robot) for e in ev] == [("delivered", "b"), ("dropped", "b"),
                                               ("respawned", "")]
    # without respawn a pushed object stays in the base, delivered to nobody
    sim = _pusher_scene(make_sim, deliveries="carried", respawn=False)
    assert drive(sim, 80, {"b": Command(0, motor=(1.0, 0.0))}) == []
    assert math.hypot(sim.truth().objects[0].x - 1.5, sim.truth().objects[0].y) < 0.5


def test_frozen_robot_stays_put_and_ignores_commands(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0}])
    drive(sim, 10, {"a": Command(0, motor=(1.0, 0.0))})
    sim.freeze("a")
    x0 = sim.truth().robots[0].x
    drive(sim, 20, {"a": Command(0, motor=(1.0, 1.0), led=1.0)})
    tr = sim.truth().robots[0]
    assert abs(tr.x - x0) < 1e-3 and tr.led == 0.0
    assert abs(sim.perceptions()["a"].self_state.v) < 1e-3  # still perceived
    sim.unfreeze("a")
    drive(sim, 5)
    assert abs(sim.truth().robots[0].x - x0) < 2e-3  # motors stay stopped until a new command
    drive(sim, 10, {"a": Command(0, motor=(1.0, 0.0))})
    assert sim.truth().robots[0].x - x0 > 0.1


def test_frozen_robot_gets_its_events_when_it_comes_back(make_sim, drive):
    sim = _pusher_scene(make_sim)
    ev = []
    while not ev:  # push until the object enters the base
        ev = drive(sim, 1, {"b": Command(0, motor=(1.0, 0.0))})
    assert [(e.kind, e.robot) for e in ev][0] == ("delivered", "b")
    sim.freeze("b")  # b's process dies before it has perceived its delivery
    for _ in range(3):  # the world goes on perceiving (and not sending) for frozen b
        assert sim.perceptions()["b"].events == ()
        drive(sim, 1)
    sim.unfreeze("b")
    back = sim.perceptions()["b"].events
    assert [(e.kind, e.tick) for e in back] == [("delivered", ev[0].tick)]
    assert sim.perceptions()["b"].events == ()


def test_frozen_robot_is_not_shoved(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0.5, 0], "yaw": 0.0},
                    {"id": "b", "position": [-0.3, 0], "yaw": 0.0,
                     "morphology": {"motor_power": 20.0}}])
    sim.freeze("a")
    drive(sim, 30, {"b": Command(0, motor=(1.0, 0.0))})
    a = sim.truth().robots[0]
    assert abs(a.x - 0.5) < 5e-3 and abs(a.yaw) < 0.01
    assert sim.perceptions()["b"].self_state.bumper


def test_bumper_touches_wall_but_not_floor(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0}], arena={"size": [2.0, 2.0]})
    drive(sim, 5)
    assert not sim.perceptions()["a"].self_state.bumper
    drive(sim, 60, {"a": Command(0, motor=(1.0, 0.0))})
    assert sim.perceptions()["a"].self_state.bumper
    assert sim.truth().robots[0].x < 1.0 - FRONT + 0.01


def test_truth_and_clock(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [1, 2], "yaw": 90.0}, {"id": "b"}],
                   objects=[{"count": 3}], control_period=0.05, physics_hz=240.0)
    assert sim.robot_ids == ("a", "b") and sim.tick == 0 and sim.substeps == 12
    drive(sim, 4)
    tr = sim.truth()
    assert (tr.tick, sim.tick) == (4, 4) and tr.t == sim.t == pytest.approx(0.2)
    assert [r.id for r in tr.robots] == ["a", "b"] and [o.id for o in tr.objects] == [0, 1, 2]
    assert (tr.robots[0].x, tr.robots[0].y) == pytest.approx((1, 2), abs=1e-3)
    assert tr.robots[0].yaw == pytest.approx(math.pi / 2, abs=1e-3)
    p = sim.perceptions()["a"]
    assert p.tick == 4 and {o.id for o in p.objects} == {0, 1, 2}


def test_random_places_are_free_and_inside(make_sim):
    sim = make_sim([{"id": "r", "count": 6}], objects=[{"count": 10}], bases=[BASE],
                   arena={"size": [6.0, 6.0]}, seed=3)
    tr = sim.truth()
    xy = np.array([[o.x, o.y] for o in tr.objects])
    assert (np.abs(xy) < 3).all()
    assert (np.hypot(xy[:, 0] - 1.5, xy[:, 1]) > 0.5).all()
    rxy = np.array([[r.x, r.y] for r in tr.robots])
    d = np.hypot(*(rxy[:, None, :] - rxy[None, :, :]).transpose(2, 0, 1))
    assert d[np.triu_indices(6, 1)].min() > 0.5


def test_render_png(make_sim, tmp_path):
    from matplotlib.image import imread

    sim = make_sim([{"id": "a"}], objects=[{"count": 2}], bases=[BASE])
    sim.render_png(tmp_path / "arena.png")
    img = imread(tmp_path / "arena.png")
    assert img.shape[:2] == (480, 480)
    assert img[..., :3].std() > 0.01  # not a blank picture


def _commands(tick: int, ids) -> dict[str, Command]:
    return {rid: Command(tick, motor=(0.8 * math.cos(0.07 * tick + i), math.sin(0.05 * tick * (i + 1))),
                         grip=(tick // 15 + i) % 2 == 0, lift=(tick // 40) % 2 == 1,
                         led=0.1 * i)
            for i, rid in enumerate(ids)}


def _scenario(make_scenario):
    # "lead" starts with an object in its jaws (so grip commands give events); the rest is random
    return make_scenario([{"id": "lead", "position": [0.0, 0.0], "yaw": 0.0}, {"id": "r", "count": 2}],
                          objects=[{"shape": "cylinder", "position": [FRONT + 0.07, 0.0]},
                                   {"shape": "cylinder", "count": 2},
                                   {"shape": "cube", "mass": 2.0, "width": 0.1},
                                   {"shape": "sphere", "width": 0.15}],
                          bases=[{"id": "y", "position": [1.5, 1.5], "radius": 0.8}],
                          arena={"size": [4.0, 4.0]})


def test_determinism_two_worlds_side_by_side(make_scenario):
    sc = _scenario(make_scenario)
    a = Simulation(sc, np.random.default_rng(11))
    b = Simulation(sc, np.random.default_rng(11))
    try:
        assert a.perceptions() == b.perceptions()
        n_events = 0
        for tick in range(200):
            cmds = _commands(tick, a.robot_ids)
            for rid, cmd in cmds.items():
                a.apply(rid, cmd)
                b.apply(rid, cmd)
            ea, eb = a.step(), b.step()
            assert ea == eb, f"events differ at tick {tick}"
            assert a.perceptions() == b.perceptions(), f"perceptions differ at tick {tick}"
            n_events += len(ea)
        assert a.truth() == b.truth()
        assert n_events > 0  # the commands did make things happen
    finally:
        a.close()
        b.close()


def test_other_seed_other_world(make_scenario):
    sc = _scenario(make_scenario)
    with Simulation(sc, np.random.default_rng(11)) as a, Simulation(sc, np.random.default_rng(12)) as b:
        assert a.truth() != b.truth()


def test_a_snapshot_restores_poses_grasps_and_the_respawn_generator(make_sim, drive):
    import json

    a = _pusher_scene(make_sim, respawn=True)
    drive(a, 1, {"b": Command(0, grip=True)})
    drive(a, 10, {"b": Command(0, motor=(0.5, 0.2), grip=True)})
    snap = json.loads(json.dumps(a.snapshot()))  # it must survive JSON
    b = _pusher_scene(make_sim, respawn=True)
    b.restore(snap)
    assert b.tick == a.tick
    ta, tb = a.truth(), b.truth()
    for ra, rb in zip(ta.robots, tb.robots):
        assert (rb.x, rb.y, rb.yaw) == pytest.approx((ra.x, ra.y, ra.yaw), abs=1e-6)
    assert (tb.objects[0].x, tb.objects[0].y) == pytest.approx((ta.objects[0].x, ta.objects[0].y), abs=1e-6)
    assert b.perceptions()["b"].self_state.holding == 0  # the grasp came back
    # both go on alike: the held object is delivered and respawned at the same place
    cmd = {"b": Command(0, motor=(1.0, 0.0), grip=True)}
    ea, eb = drive(a, 80, cmd), drive(b, 80, cmd)
    assert [(e.kind, e.tick) for e in ea] == [(e.kind, e.tick) for e in eb] and ea
    assert ea[-1].detail == pytest.approx(eb[-1].detail, abs=1e-3)
    with pytest.raises(ValueError, match="another scenario"):
        b.restore({**snap, "objects": []})


@pytest.mark.parametrize("lift_ticks", [2, 10])  # mid-lift and fully raised
def test_a_snapshot_keeps_a_lifted_object_held(make_sim, drive, lift_ticks):
    import json

    a = _pusher_scene(make_sim)
    drive(a, 1, {"b": Command(0, grip=True)})
    drive(a, lift_ticks, {"b": Command(0, grip=True, lift=True)})
    b = _pusher_scene(make_sim)
    b.restore(json.loads(json.dumps(a.snapshot())))
    cmd = {"b": Command(0, grip=True, lift=True)}
    ea, eb = drive(a, 10, cmd), drive(b, 10, cmd)
    assert not [e for e in eb if e.kind == "dropped"] and not [e for e in ea if e.kind == "dropped"]
    assert b.truth().objects[0].z == pytest.approx(a.truth().objects[0].z, abs=0.01)
    assert b.truth().objects[0].z > 0.12  # it is up in the air, as in the original
