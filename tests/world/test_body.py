"""Robot bodies (world.body): motor limits come out of the physics, not a table."""

from __future__ import annotations

import math

import pytest

from swarm.config import MorphologyConfig
from swarm.protocol import Command
from world.body import REFERENCE_OBJECT_FRICTION, G, geometry

FRONT = 0.22  # default chassis length / 2


def test_drive_force_follows_motor_power_and_tyres_have_traction():
    for power in (0.3, 3.0, 6.0, 20.0):
        g = geometry(MorphologyConfig(motor_power=power), floor_friction=0.8)
        assert g.drive_force == pytest.approx(power * G * 0.8 * REFERENCE_OBJECT_FRICTION)
        assert g.wheel_torque == pytest.approx(g.drive_force / 2 * 0.08)
        # tyre grip on (a conservative share of) the weight exceeds the drive force
        assert g.wheel_friction * 0.8 * g.total_mass * G * 0.6 > g.drive_force


def test_robot_drives_forward_at_its_motor_speed(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"motor_speed": 0.15}}])
    drive(sim, 10, {"a": Command(0, motor=(1.0, 0.0))})  # accelerate
    x1 = sim.truth().robots[0].x
    drive(sim, 20, {"a": Command(0, motor=(1.0, 0.0))})
    tr = sim.truth().robots[0]
    assert (tr.x - x1) / 2.0 == pytest.approx(0.15, rel=0.05)
    assert abs(tr.y) < 0.01 and abs(tr.yaw) < 0.02
    assert sim.perceptions()["a"].self_state.v == pytest.approx(0.15, rel=0.05)


def test_half_command_gives_half_speed_and_reverse_goes_back(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 90.0}])
    drive(sim, 20, {"a": Command(0, motor=(-0.5, 0.0))})
    assert sim.perceptions()["a"].self_state.v == pytest.approx(-0.1, rel=0.05)
    assert sim.truth().robots[0].y < -0.15


def test_turn_command_turns_left_at_turn_speed(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"turn_speed": 1.0}}])
    drive(sim, 10, {"a": Command(0, motor=(0.0, 1.0))})
    yaw1 = sim.truth().robots[0].yaw
    drive(sim, 5, {"a": Command(0, motor=(0.0, 1.0))})
    assert sim.truth().robots[0].yaw - yaw1 == pytest.approx(0.5, rel=0.05)
    assert sim.perceptions()["a"].self_state.w == pytest.approx(1.0, rel=0.05)


def _push(make_sim, drive, power: float, mass: float, seconds: float = 3.0):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"motor_power": power}}],
                   objects=[{"shape": "cylinder", "width": 0.2, "mass": mass, "friction": 0.6,
                             "position": [FRONT + 0.1 + 0.01, 0.0]}])
    x0 = sim.truth().objects[0].x
    drive(sim, round(seconds / 0.1), {"a": Command(0, motor=(1.0, 0.0))})
    tr = sim.truth()
    return tr.objects[0].x - x0, tr.robots[0].x, sim.perceptions()["a"].self_state


def test_strong_robot_pushes_a_two_kg_object(make_sim, drive):
    moved, _, me = _push(make_sim, drive, power=6.0, mass=2.0)
    assert moved > 0.4
    assert me.bumper  # the object presses on the chassis front


def test_weak_robot_cannot_push_a_five_kg_object(make_sim, drive):
    moved, robot_x, _ = _push(make_sim, drive, power=0.3, mass=5.0)
    assert abs(moved) < 0.03 and robot_x < 0.05


def test_very_strong_motor_is_not_limited_by_traction(make_sim, drive):
    # 15 kg at friction 0.6 needs 71 N, more than plain tyres (friction 1) give on a 10 kg robot
    moved, _, _ = _push(make_sim, drive, power=20.0, mass=15.0)
    assert moved > 0.3


def test_weak_robot_still_drives_and_pushes_what_it_can(make_sim, drive):
    # the same weak motor moves itself and a light object: the heavy one stopped it
    moved, _, _ = _push(make_sim, drive, power=0.3, mass=0.25)
    assert moved > 0.3
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"motor_power": 0.3}}])
    drive(sim, 30, {"a": Command(0, motor=(1.0, 0.0))})
    assert sim.truth().robots[0].x > 0.4


def test_led_value_reaches_other_robots(make_sim, drive):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0},
                    {"id": "b", "position": [2, 0], "yaw": 180.0}])
    drive(sim, 1, {"a": Command(0, led=0.7)})
    seen = sim.perceptions()["b"].robots
    assert [(r.id, r.led) for r in seen] == [("a", 0.7)]
    assert seen[0].x == pytest.approx(2.0, abs=0.01) and abs(seen[0].y) < 0.01
    assert abs(abs(seen[0].yaw) - math.pi) < 0.01
