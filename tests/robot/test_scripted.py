from __future__ import annotations

import numpy as np

from swarm import config
from swarm.protocol import Perception, SeenBase, SeenObject, SeenRobot, SelfState, WorldEvent
from swarm.robot.scripted import ScriptedController, nearest_free_object, steer_to

SC = config.from_dict({
    "world": {"bases": [{"id": "low", "position": [1.0, 1.0], "value": 20.0},
                        {"id": "high", "position": [-3.0, 3.0], "value": 10000.0}]},
    "robots": [{"id": "r1", "target_base": "best"}]})


def obj(x, y, i=0):
    return SeenObject(i, "cylinder", 0.12, 0.18, 1.0, 0.6, x, y, 0.09, 0.0)


def perc(tick=0, objects=(), robots=(), gripper="open", events=(), bumper=False, v=0.0):
    return Perception(tick, tick * 0.1, SelfState(v, 0.0, gripper, False, bumper,
                                                   0 if gripper == "holding" else -1),
                      objects=tuple(objects),
                      bases=(SeenBase("low", 1.0, 0.2, 0.5), SeenBase("high", -2.0, 3.0, 0.5)),
                      robots=tuple(robots), events=tuple(events))


def controller():
    return ScriptedController(SC, SC.robots[0], np.random.default_rng(0))


def test_steer_to_turns_towards_the_side_of_the_target():
    fwd, turn = steer_to(1.0, 0.0)
    assert fwd == 1.0 and turn == 0.0
    assert steer_to(0.0, 1.0)[1] > 0  # left is positive yaw
    assert steer_to(0.0, -1.0)[1] < 0
    assert steer_to(-1.0, 0.1)[0] == 0.0  # behind: turn on the spot


def test_nearest_free_object_skips_objects_another_robot_is_at():
    p = perc(objects=[obj(1.0, 0.0, 0), obj(2.0, 0.0, 1)], robots=[SeenRobot("r2", 1.1, 0.0, 0, 0, 0)])
    assert nearest_free_object(p).id == 1


def test_approach_then_grip_then_carry_to_the_best_base():
    c = controller()
    cmd = c.step(perc(0, [obj(1.5, 0.6)]))
    assert c.state() == "approach" and cmd.motor[1] > 0 and not cmd.grip
    front = SC.robots[0].morphology.chassis[0] / 2
    cmd = c.step(perc(1, [obj(front + 0.05, 0.0)]))
    assert cmd.grip and c.state() == "grasp"
    c.step(perc(2, [obj(front + 0.05, 0.0)], gripper="holding"))
    assert c.state() == "carry"
    cmd = c.step(perc(3, [obj(front + 0.05, 0.0)], gripper="holding"))
    assert cmd.grip and cmd.motor[1] > 0  # "high" base is to the left-front


def test_delivery_makes_it_open_and_back_off():
    c = controller()
    c._state = "carry"
    ev = WorldEvent("delivered", 5, 0.5, "r1", 0, "high")
    cmd = c.step(perc(5, gripper="holding", events=[ev]))
    assert c.state() == "backoff" and not cmd.grip and cmd.motor[0] < 0


def test_stuck_against_something_backs_off():
    c = controller()
    states, motors = [], []
    for k in range(40):
        cmd = c.step(perc(k, [obj(2.0, 0.0)], bumper=True, v=0.0))
        states.append(c.state())
        motors.append(cmd.motor)
    # deterministic: once stuck it reverses, then turns on the spot, and is still backing off
    k = states.index("backoff")
    assert 0 < k < 30 and set(states[k:]) == {"backoff"}
    assert motors[k] == (-0.6, 0.0) and motors[-1] == (0.0, -1.0)


def test_nothing_in_sight_searches():
    c = controller()
    cmd = c.step(perc(0))
    assert c.state() == "search" and cmd.motor[1] != 0.0


# -- passing robots in the way (detour) ---------------------------------------------------------

def _robot(x, y):
    return SeenRobot("o", x, y, 0.1, 0.0, 0.0)


def test_detour_passes_a_robot_dead_ahead_on_the_right_and_one_aside_away_from_it():
    from swarm.robot.scripted import detour
    assert detour([], 3.0, 0.0) == (3.0, 0.0)
    x, y = detour([_robot(0.8, 0.0)], 3.0, 0.0)
    assert y < -0.5 and abs(x - 0.8) < 1e-9          # dead ahead: keep right
    assert detour([_robot(0.8, 0.2)], 3.0, 0.0)[1] < 0  # left of the line: pass on its right
    assert detour([_robot(0.8, -0.2)], 3.0, 0.0)[1] > 0  # right of it: pass on its left
    for other in (_robot(-0.8, 0.0), _robot(0.8, 0.9), _robot(2.0, 0.0), _robot(2.9, 0.0)):
        assert detour([other], 3.0, 0.0) == (3.0, 0.0)  # behind, aside, far, at the target


def _meet(avoid: bool) -> tuple[float, list[float]]:
    """Two unicycles driving at each other's start along one line, each steering at its goal
    behind the other (turn rate 2 rad/s, 0.5 m/s): the closest their centres came, and how far
    each ended from its goal."""
    from swarm.robot.scripted import detour
    pose = [np.array([0.0, 0.0, 0.0]), np.array([4.0, 0.0, np.pi])]
    goal = [np.array([5.0, 0.0]), np.array([-1.0, 0.0])]
    closest = np.inf
    for _ in range(300):
        motors = []
        for i in (0, 1):
            x, y, th = pose[i]
            c, s = np.cos(th), np.sin(th)

            def local(px, py, c=c, s=s, x=x, y=y):
                return (c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y))
            gx, gy = local(*goal[i])
            ox, oy = local(*pose[1 - i][:2])
            if avoid:
                gx, gy = detour([_robot(ox, oy)], gx, gy)
            motors.append(steer_to(gx, gy, gain=1.5))
        for i, (fwd, turn) in enumerate(motors):
            pose[i] = pose[i] + 0.1 * np.array([0.5 * fwd * np.cos(pose[i][2]),
                                                0.5 * fwd * np.sin(pose[i][2]), 2.0 * turn])
        closest = min(closest, float(np.hypot(*(pose[0][:2] - pose[1][:2]))))
    return closest, [float(np.hypot(*(pose[i][:2] - goal[i]))) for i in (0, 1)]


def test_two_robots_meeting_head_on_both_keep_right_and_pass():
    closest, left = _meet(avoid=True)
    assert closest > 0.45 and max(left) < 0.3  # chassis 0.38 m wide: they never touch
    closest, _ = _meet(avoid=False)
    assert closest < 0.1  # straight at the target they drive through each other's place
