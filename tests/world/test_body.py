"""Robot bodies (world.body): motor limits come out of the physics, not a table."""

from __future__ import annotations

import math

import pytest

from swarm.config import MorphologyConfig
from swarm.protocol import Command
from world.body import (
    CASTER_RADIUS,
    MAX_COMBINED_FRICTION,
    PUSH_HEIGHT,
    REFERENCE_OBJECT_FRICTION,
    TRACTION_MARGIN,
    G,
    geometry,
)

FRONT = 0.22  # default chassis length / 2


def test_drive_force_follows_motor_power_and_tyres_have_traction():
    for power in (0.3, 3.0, 6.0, 20.0, 25.0):
        g = geometry(MorphologyConfig(motor_power=power), floor_friction=0.8)
        assert g.drive_force == pytest.approx(power * G * 0.8 * REFERENCE_OBJECT_FRICTION)
        assert g.drive_force == g.rated_force
        assert g.wheel_torque == pytest.approx(g.drive_force / 2 * 0.08)
        # the tyres grip with the margin on the load the wheels keep while pushing with the full
        # drive force (part of the weight tips onto the rear caster)
        caster_x = -g.length / 2 + CASTER_RADIUS + 0.02
        wheelbase = g.wheel_x - caster_x
        load = -caster_x / wheelbase * g.total_mass * G - g.drive_force * PUSH_HEIGHT / wheelbase
        assert g.wheel_friction * 0.8 * load >= TRACTION_MARGIN * g.drive_force * (1 - 1e-9)


def test_robot_too_light_for_its_motor_is_limited_by_its_tyres():
    heavy = geometry(MorphologyConfig(motor_power=40.0), floor_friction=0.8)
    light = geometry(MorphologyConfig(motor_power=16.0, mass=3.0), floor_friction=0.8)
    for g in (heavy, light):
        assert g.drive_force < g.rated_force
        assert g.wheel_friction * 0.8 == pytest.approx(MAX_COMBINED_FRICTION)
    assert heavy.drive_force > 20.0 * G * 0.8  # the default chassis still transmits > 20 kg
    assert light.drive_force < heavy.drive_force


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


def _push(make_sim, drive, power: float, mass: float, seconds: float = 3.0,
          friction: float = 0.6):
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"motor_power": power}}],
                   objects=[{"shape": "cylinder", "width": 0.2, "mass": mass,
                             "friction": friction, "position": [FRONT + 0.1 + 0.01, 0.0]}])
    x0 = sim.truth().objects[0].x
    drive(sim, round(seconds / 0.1), {"a": Command(0, motor=(1.0, 0.0))})
    tr = sim.truth()
    return tr.objects[0].x - x0, tr.robots[0].x, sim.perceptions()["a"].self_state


def _push_track(make_sim, drive, power: float, mass: float, friction: float,
                times: tuple[float, ...]) -> list[float]:
    """How far the object has moved at each of `times` (s) while the robot drives into it."""
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0,
                     "morphology": {"motor_power": power}}],
                   objects=[{"shape": "cylinder", "width": 0.2, "mass": mass,
                             "friction": friction, "position": [FRONT + 0.1 + 0.01, 0.0]}])
    x0 = sim.truth().objects[0].x
    moved, ticks = [], 0
    for t in times:
        drive(sim, round(t / 0.1) - ticks, {"a": Command(0, motor=(1.0, 0.0))})
        ticks = round(t / 0.1)
        moved.append(sim.truth().objects[0].x - x0)
    return moved


# (mass kg, friction): Tab. 9.3's heaviest and grippiest, a light one, and our heaviest; the
# power needed to push each is mass · friction (kg)
THRESHOLD_CASES = [(1.0, 1.0), (5.0, 1.0), (20.0, 1.0)]


@pytest.mark.parametrize(("mass", "friction"), THRESHOLD_CASES)
def test_too_weak_robot_does_not_creep_a_heavy_object(make_sim, drive, mass, friction):
    # 0.8x the needed power: the bump shoves the object a few cm, then it must stay put for a
    # minute (it used to creep 0.3-0.8 m as the solver lifted it or hung the robot on it)
    after_bump, after_minute = _push_track(make_sim, drive, 0.8 * mass * friction, mass,
                                           friction, (1.0, 60.0))
    assert abs(after_minute) < 0.06
    assert abs(after_minute - after_bump) < 0.03


@pytest.mark.parametrize(("mass", "friction"), THRESHOLD_CASES)
def test_slightly_stronger_robot_pushes_at_speed(make_sim, drive, mass, friction):
    # 1.2x the needed power: the object goes along at well over half the motor speed (0.2 m/s)
    (moved,) = _push_track(make_sim, drive, 1.2 * mass * friction, mass, friction, (5.0,))
    assert moved > 0.6


@pytest.mark.parametrize(("mass", "friction", "ratio"), [(20.0, 1.0, 1.5), (15.0, 0.6, 2.0)])
def test_heavy_object_moves_with_a_margin_of_power(make_sim, drive, mass, friction, ratio):
    # it used to stall: the wheels' motors reached 2/3 of their torque (solver not converged)
    (moved,) = _push_track(make_sim, drive, ratio * mass * friction, mass, friction, (5.0,))
    assert moved > 0.6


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
    assert (seen[0].gripper, seen[0].lifted) == ("open", False)


def test_a_robots_gripper_state_is_visible_to_others(make_sim, drive):
    """§9.7.1.2's validity checks read whether another robot's gripper is closed and raised."""
    sim = make_sim([{"id": "a", "position": [0, 0], "yaw": 0.0},
                    {"id": "b", "position": [2, 0], "yaw": 180.0}])
    drive(sim, 30, {"a": Command(0, grip=True, lift=True)})
    (seen,) = sim.perceptions()["b"].robots
    assert (seen.gripper, seen.lifted) == ("closed", True)
    assert sim.perceptions()["a"].self_state.gripper == "closed"


def _flush_along_top_wall(make_sim, drive, rear: str):
    """A robot driven at a shallow angle into the top wall of a 6 x 6 m arena until it lies
    flush along it, heading along the wall."""
    sim = make_sim([{"id": "a", "position": [-1.0, 2.45], "yaw": 20.0, "morphology": {"rear": rear}}],
                   arena={"size": [6.0, 6.0]})
    drive(sim, 90, {"a": Command(0, motor=(1.0, 0.0))})
    tr = sim.truth().robots[0]
    assert abs(tr.yaw) < 0.01 and tr.y == pytest.approx(3.0 - 0.19, abs=0.005)  # flush
    assert sim.perceptions()["a"].self_state.bumper
    return sim


def test_a_square_robot_flush_along_a_wall_cannot_turn(make_sim, drive):
    # turning on the spot about the axle, a rear corner would swing into the wall: it only slides
    sim = _flush_along_top_wall(make_sim, drive, "square")
    for motor in ((0.0, 1.0), (0.0, -1.0), (0.3, -1.0), (-0.3, 1.0), (1.0, -1.0), (-1.0, -1.0)):
        drive(sim, 20, {"a": Command(0, motor=motor)})
        tr = sim.truth().robots[0]
        assert abs(tr.yaw) < 0.02 and tr.y > 2.8


def test_a_round_backed_robot_flush_along_a_wall_turns_away_from_it(make_sim, drive):
    sim = _flush_along_top_wall(make_sim, drive, "round")
    drive(sim, 8, {"a": Command(0, motor=(0.0, -1.0))})  # nose away from the wall
    assert -1.6 < sim.truth().robots[0].yaw < -0.5
    drive(sim, 20, {"a": Command(0, motor=(1.0, 0.0))})
    assert sim.truth().robots[0].y < 2.7


def test_round_rear_keeps_the_rear_caster_inside_the_half_disc():
    square = geometry(MorphologyConfig(), floor_friction=0.8)
    round_ = geometry(MorphologyConfig(rear="round"), floor_friction=0.8)
    assert square.rear == pytest.approx(-0.22)
    assert round_.rear == pytest.approx(round_.wheel_x - 0.19)
    # the caster sits inside the disc, so the wheels carry more of the weight's tipping moment:
    # a shorter wheelbase, but the default motor's force is still transmitted
    assert round_.drive_force == square.drive_force == square.rated_force
