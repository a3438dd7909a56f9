"""Gripper (world.gripper): seizing, releasing, lifting and pulling are force-limited physics."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.config import MorphologyConfig
from swarm.protocol import Command
from world.body import geometry
from world.gripper import LIFT_HEIGHT, between_jaws

FRONT = 0.22


def test_between_jaws_mask():
    g = geometry(MorphologyConfig(gripper_length=0.12, gripper_span=0.3), 0.8)
    x = np.array([0.28, 0.28, 0.40, 0.28, 0.28, 0.10])
    y = np.array([0.0, 0.14, 0.0, 0.16, 0.0, 0.0])
    bottom = np.array([0.0, 0.0, 0.0, 0.0, 0.2, 0.0])
    width = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
    # inside; at the side but inside; beyond the tips; outside the span; lifted above; behind
    assert between_jaws(x, y, bottom, width, g).tolist() == [True, True, False, False, False,
                                                             False]
    too_wide = between_jaws(np.array([0.28]), np.array([0.0]), np.array([0.0]),
                            np.array([0.31]), g)
    assert not too_wide[0]


def _robot(**morph):
    return {"id": "a", "position": [0, 0], "yaw": 0.0, "morphology": morph}


def _object(mass=1.0, friction=0.6, width=0.1, x=FRONT + 0.06):
    return {"shape": "cylinder", "width": width, "height": 0.18, "mass": mass,
            "friction": friction, "position": [x, 0.0]}


def test_close_on_object_picks_and_open_drops(make_sim, drive):
    sim = make_sim([_robot()], objects=[_object()])
    ev = drive(sim, 1, {"a": Command(0, grip=True)})
    assert [(e.kind, e.robot, e.object, e.tick) for e in ev] == [("picked", "a", 0, 1)]
    me = sim.perceptions()["a"].self_state
    assert (me.gripper, me.holding, me.bumper) == ("holding", 0, False)
    ev = drive(sim, 1, {"a": Command(0, grip=False)})
    assert [(e.kind, e.object) for e in ev] == [("dropped", 0)]
    p = sim.perceptions()["a"]
    assert (p.self_state.gripper, p.self_state.holding) == ("open", -1)
    assert [e.kind for e in p.events] == ["dropped"]


def test_close_on_nothing_is_closed_and_must_reopen(make_sim, drive):
    sim = make_sim([_robot()], objects=[_object(x=1.0)])
    assert drive(sim, 3, {"a": Command(0, grip=True)}) == []
    assert sim.perceptions()["a"].self_state.gripper == "closed"
    # drive onto the object with the gripper closed: nothing is seized
    ev = drive(sim, 30, {"a": Command(0, motor=(1.0, 0.0), grip=True)})
    assert ev == [] and sim.perceptions()["a"].self_state.holding == -1


def test_held_object_follows_when_driving_backwards(make_sim, drive):
    sim = make_sim([_robot()], objects=[_object(mass=1.0)])
    drive(sim, 1, {"a": Command(0, grip=True)})
    ev = drive(sim, 20, {"a": Command(0, motor=(-1.0, 0.0), grip=True)})
    tr = sim.truth()
    assert ev == []
    assert tr.robots[0].x < -0.3
    assert tr.objects[0].x - tr.robots[0].x == pytest.approx(FRONT + 0.06, abs=0.01)


def test_weak_grip_loses_heavy_object_when_pulling(make_sim, drive):
    # 5 kg of friction 1.0 drag with 5·9.81·0.8 N; the jaws hold 2·1.0·1 kg-force
    sim = make_sim([_robot(closing_force=1.0, motor_power=6.0)],
                   objects=[_object(mass=5.0, friction=1.0)])
    drive(sim, 1, {"a": Command(0, grip=True)})
    ev = drive(sim, 20, {"a": Command(0, motor=(-1.0, 0.0), grip=True)})
    assert [(e.kind, e.detail.get("slipped")) for e in ev] == [("dropped", 1.0)]
    assert sim.truth().objects[0].x == pytest.approx(FRONT + 0.06, abs=0.06)
    assert sim.perceptions()["a"].self_state.gripper == "closed"


def test_barbed_jaws_pull_what_smooth_jaws_lose(make_sim, drive):
    # 4 kg of friction 1.0 drags with 31 N: smooth jaws at 1 kg-force hold 20 N, barbed 39 N
    kept = {}
    for form in ("normal", "barb"):
        sim = make_sim([_robot(closing_force=1.0, motor_power=6.0, form=form)],
                       objects=[_object(mass=4.0, friction=1.0)])
        drive(sim, 1, {"a": Command(0, grip=True)})
        drive(sim, 20, {"a": Command(0, motor=(-1.0, 0.0), grip=True)})
        kept[form] = sim.perceptions()["a"].self_state.holding == 0
    assert kept == {"normal": False, "barb": True}


def test_barbs_narrow_the_mouth(make_sim, drive):
    # a 0.26 m cylinder fits a 0.3 m span: smooth 0.2 m jaws take it in and seize it; 3 cm barbs
    # stop it at the jaw tips, where it is pushed along but cannot be seized
    picked = {}
    for form in ("normal", "barb"):
        sim = make_sim([_robot(form=form, gripper_length=0.2)],
                       objects=[_object(width=0.26, x=FRONT + 0.2 + 0.2)])
        drive(sim, 30, {"a": Command(0, motor=(1.0, 0.0))})
        rel_x = sim.perceptions()["a"].objects[0].x
        picked[form] = [e.kind for e in drive(sim, 1, {"a": Command(0, grip=True)})]
        if form == "barb":
            assert rel_x > FRONT + 0.2
    assert picked == {"normal": ["picked"], "barb": []}


def test_light_object_is_lifted(make_sim, drive):
    sim = make_sim([_robot(lifting_force=40.0)], objects=[_object(mass=1.0)])
    drive(sim, 1, {"a": Command(0, grip=True)})
    ev = drive(sim, 10, {"a": Command(0, grip=True, lift=True)})
    me = sim.perceptions()["a"]
    assert ev == []
    assert me.self_state.lifted and me.self_state.holding == 0
    assert me.objects[0].z == pytest.approx(0.09 + LIFT_HEIGHT, abs=0.01)
    # lowering puts it back on the floor, still held
    drive(sim, 10, {"a": Command(0, grip=True, lift=False)})
    me = sim.perceptions()["a"]
    assert not me.self_state.lifted and me.self_state.holding == 0
    assert me.objects[0].z == pytest.approx(0.09, abs=0.005)


def test_object_too_heavy_for_lifting_force_stays_down(make_sim, drive):
    sim = make_sim([_robot(lifting_force=1.0, closing_force=30.0)], objects=[_object(mass=2.0)])
    drive(sim, 1, {"a": Command(0, grip=True)})
    ev = drive(sim, 10, {"a": Command(0, grip=True, lift=True)})
    me = sim.perceptions()["a"]
    assert [e.kind for e in ev] == ["dropped"]
    assert me.self_state.holding == -1 and me.self_state.gripper == "closed"
    assert me.objects[0].z == pytest.approx(0.09, abs=0.01)


def test_raised_gripper_cannot_seize(make_sim, drive):
    sim = make_sim([_robot()], objects=[_object()])
    drive(sim, 5, {"a": Command(0, lift=True)})
    assert sim.perceptions()["a"].self_state.lifted
    assert drive(sim, 1, {"a": Command(0, grip=True, lift=True)}) == []
    assert sim.perceptions()["a"].self_state.gripper == "closed"


def _floor_load(sim, obj_body, robot_body):
    from world.engine import pybullet as p
    return sum(c[9] for c in p.getContactPoints(bodyA=obj_body, physicsClientId=sim._client)
               if c[2] != robot_body)


@pytest.mark.parametrize("pitch", [0.0, -0.03, 0.03])
def test_a_held_object_stands_on_the_floor_under_its_own_weight(make_sim, drive, pitch):
    """Seized while the chassis rocked (nose up by 0.03 rad, as when it bumped another robot),
    a grasp fixed in all six directions hung the robot on its object: 49 N on the floor
    under a 1 kg object, the left wheel unloaded, and the robot could not turn for 900 s
    (ctf3, six learners, seed 1). Free along the vertical, the object carries only itself."""
    from world.engine import pybullet as p
    for sliding in (True, False):
        sim = make_sim([_robot()], objects=[_object(mass=1.0)])
        sim._grippers[0].sliding = sliding
        body, c = sim._robots[0].body, sim._client
        pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=c)
        p.resetBasePositionAndOrientation(body, pos, p.getQuaternionFromEuler([0, pitch, 0]),
                                          physicsClientId=c)
        drive(sim, 11, {"a": Command(0, grip=True)})
        load = _floor_load(sim, sim._objects[0].body, body)
        yaw0 = sim.truth().robots[0].yaw
        drive(sim, 30, {"a": Command(0, motor=(0.0, 1.0), grip=True)})
        turned = (sim.truth().robots[0].yaw - yaw0) % (2 * np.pi)
        assert sim.perceptions()["a"].self_state.holding == 0
        if sliding:
            assert load == pytest.approx(9.81, rel=0.1) and turned > 3.0
        elif pitch < 0:
            assert load > 30.0 and turned < 0.5  # the earlier grasp: the jam
