from __future__ import annotations

import math

import pytest

from swarm import config
from swarm.protocol import Perception, SeenBase, SeenObject, SelfState, WorldEvent
from swarm.robot.preprocess import collect_observation, push_observation
from swarm.robot.skills import FAILURE, RUNNING, SUCCESS, ApproachBase, ApproachObject

SC = config.from_dict({"world": {"bases": [{"id": "red", "position": [1.0, 1.0]},
                                           {"id": "black", "position": [-1.0, 1.0]}]},
                       "robots": [{"id": "r1"}]})
R = SC.robots[0]
FRONT = R.morphology.chassis[0] / 2


def obj(x, y, i=0):
    return SeenObject(i, "cylinder", 0.12, 0.18, 1.0, 0.6, x, y, 0.09, 0.0)


def perc(t=0.0, objects=(), gripper="open", events=(), bases=None, bumper=False, holding=-1):
    return Perception(int(t * 10), t, SelfState(0.0, 0.0, gripper, False, bumper, holding),
                      objects=tuple(objects),
                      bases=bases if bases is not None else (SeenBase("red", 2.0, 0.5, 0.5),
                                                             SeenBase("black", 0.0, 3.0, 0.5)),
                      events=tuple(events))


def test_approach_object_seizes_then_succeeds():
    s = ApproachObject(R)
    s.start(perc())
    st = s.step(perc(0.1, [obj(1.0, 0.3)]))
    assert st.status == RUNNING and st.motor[1] > 0 and not st.grip
    st = s.step(perc(0.2, [obj(FRONT + 0.05, 0.0)]))
    assert st.grip and st.status == RUNNING
    assert s.step(perc(0.3, [obj(FRONT + 0.05, 0.0)], gripper="holding")).status == SUCCESS


def test_approach_object_fails_when_grasp_closes_on_nothing_or_nothing_is_seen():
    s = ApproachObject(R)
    s.start(perc())
    s.step(perc(0.1, [obj(FRONT + 0.05, 0.0)]))
    assert s.step(perc(0.2, [obj(FRONT + 0.05, 0.0)], gripper="closed")).status == FAILURE
    s = ApproachObject(R, blind_limit=3)
    s.start(perc())
    statuses = [s.step(perc(0.1 * k)).status for k in range(1, 6)]
    assert statuses[-1] == FAILURE and statuses[0] == RUNNING


def test_approach_base_delivers_or_fails_when_the_object_is_lost():
    s = ApproachBase("r1", "red")
    s.start(perc(gripper="holding", holding=0))
    st = s.step(perc(0.1, gripper="holding", holding=0))
    assert st.status == RUNNING and st.grip and st.motor[0] > 0
    done = perc(0.2, events=[WorldEvent("delivered", 2, 0.2, "r1", 0, "red")])
    assert s.step(done).status == SUCCESS
    s.start(perc(gripper="holding", holding=0))
    assert s.step(perc(0.3, gripper="open")).status == FAILURE
    # delivering to another base is not this skill's success
    s.start(perc(gripper="holding", holding=0))
    other = perc(0.4, events=[WorldEvent("delivered", 4, 0.4, "r1", 0, "black")])
    assert s.step(other).status == FAILURE


def test_approach_base_without_load_succeeds_on_the_base():
    s = ApproachBase("r1", "red")
    s.start(perc())
    on = perc(0.1, bases=(SeenBase("red", 0.1, 0.0, 0.5),))
    assert s.step(on).status == SUCCESS


def test_push_observation_eq_7_3():
    o = push_observation(perc(objects=[obj(0.0, 1.0)]), "red", 8.0)
    assert o[0] == pytest.approx(math.hypot(2.0, 0.5)) and o[1] == pytest.approx(math.atan2(0.5, 2))
    assert o[2] == pytest.approx(1.0) and o[3] == pytest.approx(math.pi / 2)
    blind = push_observation(perc(bases=()), "red", 8.0)
    assert list(blind) == [8.0, math.pi, 8.0, math.pi]


def test_push_observation_puts_a_held_object_at_zero_only_when_asked():
    """held_observation = "zero": the held object is q at d_q = 0 even where a free one is
    nearer; "seen" (the thesis' reading): the nearest object at its distance."""
    p = perc(objects=[obj(0.33, 0.0, 1), obj(0.0, 0.3)], holding=1, gripper="holding")
    seen = push_observation(p, "red", 8.0)
    assert seen[2] == pytest.approx(0.3) and seen[3] == pytest.approx(math.pi / 2)
    zero = push_observation(p, "red", 8.0, held_at_zero=True)
    assert zero[2] == 0.0 and zero[3] == pytest.approx(0.0)
    assert list(push_observation(perc(objects=[obj(0.0, 1.0)]), "red", 8.0, held_at_zero=True)) == \
        list(push_observation(perc(objects=[obj(0.0, 1.0)]), "red", 8.0))


def test_collect_observation_8_6():
    o = collect_observation(perc(objects=[obj(1.0, 0.0), obj(0.0, 2.9, 1)]), ["red", "black"], 8.0)
    # closest object (1, 0) is nearest to red (2, 0.5)
    assert o[0] == pytest.approx(1.0) and o[1] == pytest.approx(math.hypot(1.0, 0.5))
    assert o[2] == 0.0
    held = collect_observation(perc(objects=[obj(FRONT, 0.0), obj(0.0, 2.9, 1)], holding=1,
                                    gripper="holding"), ["red", "black"], 8.0)
    assert held[0] == 0.0 and held[2] == 1.0 and held[1] == pytest.approx(0.1)


def test_factored_perception_of_eq_7_6():
    from swarm.robot.preprocess import factored_perception

    p = perc(objects=[obj(1.0, 1.0, 0), obj(3.0, 0.0, 1)])
    f = factored_perception(p)
    assert f[("object", "distance")] == pytest.approx(math.sqrt(2))
    assert f[("object", "angle")] == pytest.approx(math.pi / 4)  # left of the heading: positive
    assert f[("black", "angle")] == pytest.approx(math.pi / 2) and f[("red", "distance")] > 2.0
    # the held object is not "the object": the next one is
    held = factored_perception(perc(objects=[obj(0.3, 0.0, 0), obj(3.0, 0.0, 1)], gripper="holding",
                                    holding=0))
    assert held[("object", "distance")] == pytest.approx(3.0)
    alone = factored_perception(perc(objects=[obj(0.3, 0.0, 0)], gripper="holding", holding=0))
    assert ("object", "angle") not in alone and ("red", "angle") in alone
    assert set(factored_perception(p, ("distance",))) == {("object", "distance"), ("red", "distance"),
                                                         ("black", "distance")}


def test_approach_object_does_not_apply_while_holding():
    s = ApproachObject(R)
    s.start(perc(gripper="holding", holding=0))
    st = s.step(perc(gripper="holding", holding=0))
    assert st.status == FAILURE and st.grip  # fails at once and keeps what it holds
    s.holding_succeeds = True  # the earlier reading
    s.start(perc(gripper="holding", holding=0))
    assert s.step(perc(gripper="holding", holding=0)).status == SUCCESS


def test_approach_base_does_not_apply_when_it_starts_on_the_base_empty_handed():
    on = (SeenBase("red", 0.1, 0.0, 0.5),)
    s = ApproachBase("r1", "red")
    s.start(perc(bases=on))
    assert s.step(perc(bases=on)).status == FAILURE
    s.on_base_succeeds = True
    s.start(perc(bases=on))
    assert s.step(perc(bases=on)).status == SUCCESS


def test_a_stuck_carry_backs_off_twice_before_it_fails():
    s = ApproachBase("r1", "black", stuck_limit=3)
    s.start(perc(gripper="holding", holding=0))
    motors, statuses, t = [], [], 0.0
    for _ in range(80):
        t += 0.1
        st = s.step(perc(t, gripper="holding", holding=0, bumper=True))
        motors.append(st.motor)
        statuses.append(st.status)
        if st.status != RUNNING:
            break
    assert statuses[-1] == FAILURE
    reversing = [m for m in motors if m[0] < 0]
    assert len(reversing) >= 2 * 12  # two back-offs of 12 ticks reversing each
    s = ApproachBase("r1", "black", stuck_limit=3, backoffs=0)  # the earlier skills
    s.start(perc(gripper="holding", holding=0))
    assert [s.step(perc(0.1 * k, gripper="holding", holding=0, bumper=True)).status
            for k in range(1, 6)][-1] == FAILURE


def _carry(s, distances, dt=1.0):
    """Step a carry to red whose base is at these distances, one per `dt` seconds."""
    s.start(perc(gripper="holding", holding=0))
    out = []
    for k, d in enumerate(distances, 1):
        out.append(s.step(perc(k * dt, gripper="holding", holding=0,
                               bases=(SeenBase("red", d, 0.0, 0.5),))).status)
    return out


def test_a_slow_carry_that_keeps_closing_in_is_not_given_up_at_60_s():
    statuses = _carry(ApproachBase("r1", "red"), [9.0 - 0.1 * k for k in range(80)])
    assert FAILURE not in statuses  # 80 s, 10 cm closer every second
    old = _carry(ApproachBase("r1", "red", time_limit=60.0, stall_seconds=None),
                 [9.0 - 0.1 * k for k in range(80)])
    assert old.index(FAILURE) == 60  # the earlier rule


def test_a_carry_that_stops_closing_in_fails_after_the_stall_time():
    statuses = _carry(ApproachBase("r1", "red"), [5.0 - 0.1 * k for k in range(10)] + [4.1] * 30)
    assert statuses.index(FAILURE) == 9 + 21  # best at 4.1 m after 10 s; 20 s later it gives up
