from __future__ import annotations

import math

import msgpack
import pytest

from swarm.bus import codec
from swarm.errors import ProtocolError
from swarm.protocol import (
    Command,
    Perception,
    Recognition,
    RobotStatus,
    SeenBase,
    SeenObject,
    SeenRobot,
    SelfState,
    Truth,
    TruthObject,
    TruthRobot,
    WorldEvent,
)


def perception() -> Perception:
    return Perception(
        tick=7, t=0.7, self_state=SelfState(0.1, -0.2, "holding", True, False, 3),
        objects=(SeenObject(3, "cube", 0.1, 0.18, 1.5, 0.6, 0.4, -0.1, 0.05, 0.3),),
        bases=(SeenBase("red", 2.0, -1.0, 0.5),),
        robots=(SeenRobot("r2", 1.0, 1.0, 0.0, 3.1, 0.42),),
        events=(WorldEvent("picked", 7, 0.7, "r1", 3, ""),))


MESSAGES = [
    perception(),
    Command(tick=7, motor=(0.5, -1.0), grip=True, lift=False, led=0.3),
    Command(tick=8, done=True),
    RobotStatus("r1", 7, 0.7, "scripted", "carry", 2, 0.3, dropped=1, extra={"regions": 4.0}),
    WorldEvent("delivered", 9, 0.9, "r1", 3, "red", wall=1.7e9, detail={"x": 1.0}),
    Truth(3, 0.3, robots=(TruthRobot("r1", 1, 2, 0.5, 0.1),), objects=(TruthObject(0, 1, 2, 0),)),
    Recognition("r2", 40.0, "r1", 10.0, 39.5, ((10.0, 20.0, "approach_object"), (20.0, 39.5, "")),
                imported=3),
]


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
def test_round_trip(msg):
    assert codec.decode(codec.encode(msg), type(msg)) == msg


def raw_cmd(**changes) -> bytes:
    data = {"type": "cmd", "v": 2, "tick": 1, "motor": [0.1, 0.2], "grip": False, "lift": False,
            "led": 0.0, "done": False}
    data.update(changes)
    return msgpack.packb({k: v for k, v in data.items() if v is not ...})


@pytest.mark.parametrize("payload, fragment", [
    (b"\xc1garbage", "msgpack"),
    (msgpack.packb([1, 2, 3]), "not a map"),
    (raw_cmd(type="status"), "expected 'cmd'"),
    (raw_cmd(v=1), "schema version"),
    (raw_cmd(done=...), "missing field 'done'"),
    (raw_cmd(done=0), "cmd.done: expected a boolean"),
    (raw_cmd(tick=...), "missing field 'tick'"),
    (raw_cmd(tick="1"), "cmd.tick: expected an integer"),
    (raw_cmd(tick=-1), "cmd.tick"),
    (raw_cmd(grip=1), "cmd.grip: expected a boolean"),
    (raw_cmd(motor=[0.1]), "cmd.motor"),
    (raw_cmd(motor=[0.1, math.nan]), "non-finite"),
    (raw_cmd(motor=[0.1, math.inf]), "non-finite"),
    (raw_cmd(motor=[3.0, 0.0]), "outside"),
    (raw_cmd(led=True), "cmd.led: expected a number"),
    (raw_cmd(extra_field=1), "unknown field"),
])
def test_bad_command_is_rejected(payload, fragment):
    with pytest.raises(ProtocolError, match=fragment):
        codec.decode(payload, Command)


def test_oversized_payload_is_rejected():
    with pytest.raises(ProtocolError, match="exceeds"):
        codec.decode(b"\x00" * (codec.MAX_PAYLOAD + 1), Command)


def test_too_long_list_is_rejected():
    data = msgpack.unpackb(codec.encode(perception()))
    data["objects"] = data["objects"] * (codec.MAX_ITEMS + 1)
    with pytest.raises(ProtocolError, match="more than"):
        codec.decode(msgpack.packb(data), Perception)


def test_bad_nested_field_is_named():
    data = msgpack.unpackb(codec.encode(perception()))
    data["robots"][0][5] = float("nan")  # led
    with pytest.raises(ProtocolError, match=r"perception.robots\[0\].led"):
        codec.decode(msgpack.packb(data), Perception)
    data = msgpack.unpackb(codec.encode(perception()))
    data["self_state"][2] = "half-open"
    with pytest.raises(ProtocolError, match="gripper"):
        codec.decode(msgpack.packb(data), Perception)


def test_unknown_event_kind_is_rejected():
    ev = msgpack.unpackb(codec.encode(WorldEvent("late", 1, 0.1, "r1")))
    ev["kind"] = "explode"
    with pytest.raises(ProtocolError, match="kind"):
        codec.decode(msgpack.packb(ev), WorldEvent)


def test_every_type_has_a_version():
    assert set(codec.schema_versions()) == {"perception", "cmd", "status", "event", "truth",
                                            "recognition"}


def test_a_bad_recognition_is_rejected_naming_the_field():
    data = msgpack.unpackb(codec.encode(MESSAGES[-1]))
    data["timeline"][1] = [20.0, math.nan, ""]
    with pytest.raises(ProtocolError, match=r"^recognition.timeline\[1\]\[1\]: non-finite"):
        codec.decode(msgpack.packb(data), Recognition)
    data = msgpack.unpackb(codec.encode(MESSAGES[-1]))
    data["imported"] = -1
    with pytest.raises(ProtocolError, match=r"^recognition.imported"):
        codec.decode(msgpack.packb(data), Recognition)


def test_paths_are_named_at_every_depth():
    """The path is put together on the way out of a failed decode (nothing is formatted for a
    message that decodes): list index, record field and map key all appear."""
    data = msgpack.unpackb(codec.encode(perception()))
    data["events"] = [["delivered", 1, 0.1, "r1", 2, "red", 0.0, {"value": 1.0, "bad": "x"}]]
    with pytest.raises(ProtocolError, match=r"^perception.events\[0\].detail.bad: expected a number"):
        codec.decode(msgpack.packb(data), Perception)
    data = msgpack.unpackb(codec.encode(perception()))
    data["objects"][0][6] = math.inf  # x
    with pytest.raises(ProtocolError, match=r"^perception.objects\[0\].x: non-finite"):
        codec.decode(msgpack.packb(data), Perception)
    with pytest.raises(ProtocolError, match=r"^cmd.motor\[1\]: 3.0 outside"):
        codec.decode(raw_cmd(motor=[0.0, 3.0]), Command)
