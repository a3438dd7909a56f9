from __future__ import annotations

import json

import pytest

from swarm.motivation import MotivationConfig, build
from swarm.motivation.drives import CollectDeliverDrive, PushDrive
from swarm.motivation.layer import MotivationLayer
from swarm.motivation.state import SCHEMA_VERSION, MotivationState
from tests.motivation.helpers import base, event, obj, perception

VALUES = {"red": 20.0, "black": 10000.0}


def layer():
    return MotivationLayer([PushDrive(goal_base="red", threshold=0.02),
                            CollectDeliverDrive(base_values=VALUES, priority=1e-6)])


def perceptions():
    for k in range(30):
        objects = [obj(2.0 - 0.05 * k, 0.1, 7)] if k >= 10 else []
        events = [event("picked", "r1", 7)] if k == 12 else []
        if k == 25:
            events = [event("delivered", "r1", 7, "black")]
        yield perception(k / 10, objects=objects, bases=[base(3.0, 1.0, "red")], events=events)


def test_round_trip_through_plain_json_data():
    m = layer()
    for p in perceptions():
        m.perceive(p, "r1")
    d = m.state.to_dict()
    assert d["version"] == SCHEMA_VERSION
    assert json.loads(json.dumps(d, allow_nan=False)) == d  # plain, finite data
    back = MotivationState.from_dict(json.loads(json.dumps(d)))
    assert back == m.state
    assert back.memory[0]["q"] == 7 and back.memory[1]["collected"] == ()


def test_a_restored_layer_continues_exactly_like_the_uninterrupted_one():
    ps = list(perceptions())
    straight = layer()
    expected = [straight.perceive(p, "r1").to_dict() for p in ps]
    first = layer()
    for p in ps[:11]:
        first.perceive(p, "r1")
    checkpoint = json.dumps(first.state.to_dict())
    resumed = MotivationLayer(layer().drives, state=MotivationState.from_dict(json.loads(checkpoint)))
    assert [resumed.perceive(p, "r1").to_dict() for p in ps[11:]] == expected[11:]
    assert any(r > 0 for s in expected for r in s["r"])  # the run did earn something


def test_initial_state_round_trips_with_null_time():
    s = build(MotivationConfig(), VALUES).state
    assert s.t is None and MotivationState.from_dict(s.to_dict()) == s


def test_restoring_a_state_of_other_drives_is_an_error():
    s = build(MotivationConfig(drive="push"), {"red": 20.0}).state
    with pytest.raises(ValueError, match="drives"):
        layer().restore(s)


@pytest.mark.parametrize("change, message", [
    ({"version": 99}, "version 99"),
    ({"mu": [1.0]}, "mu has 1 values for 2 drives"),
    ({"mu": [-1.0, 0.0]}, "mu must be >= 0"),
    ({"rho": [0.0, "x"]}, "rho holds 'x'"),
    ({"active": 2}, "active must be a drive index"),
    ({"t": float("inf")}, "t must be a finite number"),
    ({"wellbeing": None}, "wellbeing"),
    ({"memory": [{}, {"collected": [float("nan")]}]}, "memory\\[1\\].collected"),
    ({"names": []}, "names"),
])
def test_from_dict_names_the_bad_key(change, message):
    d = {**layer().state.to_dict(), **change}
    with pytest.raises(ValueError, match=message):
        MotivationState.from_dict(d)
