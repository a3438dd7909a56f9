"""msgpack codec of the bus messages, with a schema version per type and validation on decode.

Wire format: a msgpack map `{"type": NAME, "v": VERSION, <field>: <value>, ...}` for each message;
nested records (seen objects, robots, events) are msgpack arrays in field order, which keeps a
perception small. `decode` checks everything a remote process could get wrong: payload size, the
type tag and version, required fields, field types, finite numbers, value ranges and list
lengths. Anything wrong raises `ProtocolError` naming the field; the receiving loop drops the
message and counts it (`swarm.bus.node`), so bad input never reaches a layer.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import msgpack

from swarm.errors import ProtocolError
from swarm.protocol import (
    EVENT_KINDS,
    GRIPPER_STATES,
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

MAX_PAYLOAD = 256 * 1024
"""Largest accepted payload in bytes."""
MAX_ITEMS = 1024
"""Longest accepted list of seen objects, robots, events."""
MAX_STR = 128
"""Longest accepted string."""
MAX_MAP = 64
"""Most entries of a `detail` / `extra` map."""


class _Bad(Exception):
    """A field that does not decode: what is wrong, and the path to it, collected on the way out
    (innermost first) so that nothing is formatted while a message decodes cleanly."""

    def __init__(self, msg: str):
        super().__init__(msg)
        self.msg = msg
        self.path: list[str] = []


class _Kind:
    def enc(self, v: Any) -> Any:
        return v

    def dec(self, v: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError


class _Float(_Kind):
    def __init__(self, lo: float = -math.inf, hi: float = math.inf):
        self.lo, self.hi = lo, hi

    def enc(self, v: Any) -> Any:
        return float(v)

    def dec(self, v: Any) -> float:
        t = type(v)
        if t is float:
            f = v
        elif t is int:
            f = float(v)
        else:
            raise _Bad(f"expected a number, got {t.__name__}")
        if self.lo <= f <= self.hi and f - f == 0.0:  # f - f is nan for inf and nan
            return f
        if not math.isfinite(f):
            raise _Bad(f"non-finite number {f!r}")
        raise _Bad(f"{f!r} outside [{self.lo}, {self.hi}]")


class _Int(_Kind):
    def __init__(self, lo: int = -(2**62), hi: int = 2**62):
        self.lo, self.hi = lo, hi

    def enc(self, v: Any) -> Any:
        return int(v)

    def dec(self, v: Any) -> int:
        if type(v) is not int:
            raise _Bad(f"expected an integer, got {type(v).__name__}")
        if not self.lo <= v <= self.hi:
            raise _Bad(f"{v!r} outside [{self.lo}, {self.hi}]")
        return v


class _Bool(_Kind):
    def enc(self, v: Any) -> Any:
        return bool(v)

    def dec(self, v: Any) -> bool:
        if type(v) is not bool:
            raise _Bad(f"expected a boolean, got {type(v).__name__}")
        return v


class _Str(_Kind):
    def __init__(self, choices: tuple[str, ...] | None = None):
        self.choices = None if choices is None else frozenset(choices)
        self._shown = choices

    def dec(self, v: Any) -> str:
        if type(v) is not str:
            raise _Bad(f"expected a string, got {type(v).__name__}")
        if len(v) > MAX_STR:
            raise _Bad(f"string longer than {MAX_STR}")
        if self.choices is not None and v not in self.choices:
            raise _Bad(f"{v!r} is not one of {self._shown}")
        return v


def _items(kinds: Any, values: list, label: Any) -> list:
    """Decode values[i] with kinds[i]; a failure gets label(i) on its path."""
    out = []
    try:
        for k, x in zip(kinds, values):
            out.append(k.dec(x))
    except _Bad as e:
        e.path.append(label(len(out)))
        raise
    return out


class _Tuple(_Kind):
    def __init__(self, *items: _Kind):
        self.items = items

    def enc(self, v: Any) -> Any:
        return [k.enc(x) for k, x in zip(self.items, v, strict=True)]

    def dec(self, v: Any) -> tuple:
        if type(v) is not list or len(v) != len(self.items):
            raise _Bad(f"expected a list of {len(self.items)} values")
        return tuple(_items(self.items, v, "[{}]".format))


class _Map(_Kind):
    """str → finite number, at most MAX_MAP entries."""

    _value = _Float()

    def enc(self, v: Any) -> Any:
        return {str(k): float(x) for k, x in v.items()}

    def dec(self, v: Any) -> dict[str, float]:
        if type(v) is not dict:
            raise _Bad("expected a map")
        if len(v) > MAX_MAP:
            raise _Bad(f"more than {MAX_MAP} entries")
        out = {}
        for k, x in v.items():
            if type(k) is not str or len(k) > MAX_STR:
                raise _Bad("keys must be short strings")
            try:
                out[k] = self._value.dec(x)
            except _Bad as e:
                e.path.append(f".{k}")
                raise
        return out


class _Record(_Kind):
    """A dataclass encoded as an array in field order."""

    def __init__(self, cls: type, spec: dict[str, _Kind]):
        self.cls, self.spec = cls, spec
        self.names = [f.name for f in fields(cls)]
        assert set(self.names) == set(spec), cls
        self.kinds = [spec[n] for n in self.names]
        self._label = lambda i: f".{self.names[i]}"

    def enc(self, v: Any) -> Any:
        return [k.enc(getattr(v, n)) for n, k in zip(self.names, self.kinds)]

    def dec(self, v: Any) -> Any:
        if type(v) is not list or len(v) != len(self.names):
            raise _Bad(f"expected a {self.cls.__name__} of {len(self.names)} fields")
        return self.cls(*_items(self.kinds, v, self._label))


class _List(_Kind):
    def __init__(self, item: _Kind, max_len: int = MAX_ITEMS):
        self.item, self.max_len = item, max_len

    def enc(self, v: Any) -> Any:
        return [self.item.enc(x) for x in v]

    def dec(self, v: Any) -> tuple:
        if type(v) is not list:
            raise _Bad("expected a list")
        if len(v) > self.max_len:
            raise _Bad(f"{len(v)} items, more than {self.max_len}")
        dec = self.item.dec
        out = []
        try:
            for x in v:
                out.append(dec(x))
        except _Bad as e:
            e.path.append(f"[{len(out)}]")
            raise
        return tuple(out)


_F, _I, _B, _S = _Float(), _Int(), _Bool(), _Str()
_TICK = _Int(0)

_EVENT_SPEC = {"kind": _Str(EVENT_KINDS), "tick": _TICK, "t": _Float(0.0), "robot": _S,
               "object": _Int(-1), "base": _S, "wall": _F, "detail": _Map()}
_EVENT = _Record(WorldEvent, _EVENT_SPEC)

_SCHEMAS: dict[type, tuple[str, int, dict[str, _Kind]]] = {
    Perception: ("perception", 1, {
        "tick": _TICK,
        "t": _Float(0.0),
        "self_state": _Record(SelfState, {
            "v": _F, "w": _F, "gripper": _Str(GRIPPER_STATES), "lifted": _B, "bumper": _B,
            "holding": _Int(-1)}),
        "objects": _List(_Record(SeenObject, {
            "id": _Int(0), "shape": _Str(("cube", "cylinder", "sphere")), "width": _Float(0.0),
            "height": _Float(0.0), "mass": _Float(0.0), "friction": _Float(0.0),
            "x": _F, "y": _F, "z": _F, "yaw": _F})),
        "bases": _List(_Record(SeenBase, {"id": _S, "x": _F, "y": _F, "radius": _Float(0.0)})),
        "robots": _List(_Record(SeenRobot, {
            "id": _S, "x": _F, "y": _F, "z": _F, "yaw": _F, "led": _F,
            "gripper": _Str(GRIPPER_STATES), "lifted": _B})),
        "events": _List(_EVENT),
    }),
    Command: ("cmd", 2, {  # 2: `done` (issue 19)
        "tick": _TICK,
        "motor": _Tuple(_Float(-1.0, 1.0), _Float(-1.0, 1.0)),
        "grip": _B, "lift": _B, "led": _F, "done": _B,
    }),
    RobotStatus: ("status", 1, {
        "id": _S, "tick": _TICK, "t": _Float(0.0), "controller": _S, "state": _S,
        "deliveries": _Int(0), "led": _F, "dropped": _Int(0), "restarts": _Int(0),
        "extra": _Map(),
    }),
    WorldEvent: ("event", 1, _EVENT_SPEC),
    Recognition: ("recognition", 1, {
        "robot": _S, "t": _Float(0.0), "demonstrator": _S, "t_start": _F, "t_end": _F,
        "timeline": _List(_Tuple(_F, _F, _S)), "imported": _Int(0),
    }),
    Truth: ("truth", 1, {
        "tick": _TICK, "t": _Float(0.0),
        "robots": _List(_Record(TruthRobot, {"id": _S, "x": _F, "y": _F, "yaw": _F, "led": _F})),
        "objects": _List(_Record(TruthObject, {"id": _Int(0), "x": _F, "y": _F, "z": _F})),
    }),
}
_BY_NAME = {name: (cls, version, spec) for cls, (name, version, spec) in _SCHEMAS.items()}


def encode(msg: Any) -> bytes:
    """msgpack bytes of a message (a dataclass of `swarm.protocol`)."""
    name, version, spec = _SCHEMAS[type(msg)]
    out: dict[str, Any] = {"type": name, "v": version}
    for field_name, kind in spec.items():
        out[field_name] = kind.enc(getattr(msg, field_name))
    return msgpack.packb(out, use_bin_type=True)


def decode(data: bytes | bytearray | memoryview, expected: type) -> Any:
    """Decode and validate a payload that must be of type `expected`; ProtocolError if not."""
    name, version, spec = _SCHEMAS[expected]
    if len(data) > MAX_PAYLOAD:
        raise ProtocolError(f"payload of {len(data)} bytes exceeds {MAX_PAYLOAD}")
    try:
        raw = msgpack.unpackb(bytes(data), raw=False, strict_map_key=True,
                              max_array_len=MAX_ITEMS * 2, max_map_len=MAX_MAP * 2)
    except Exception as e:  # msgpack raises several types; all mean the same here
        raise ProtocolError(f"not valid msgpack: {type(e).__name__}") from None
    if not isinstance(raw, dict):
        raise ProtocolError("payload is not a map")
    if raw.get("type") != name:
        raise ProtocolError(f"type {raw.get('type')!r}, expected {name!r}")
    if raw.get("v") != version:
        raise ProtocolError(f"{name} schema version {raw.get('v')!r}, expected {version}")
    unknown = set(raw) - set(spec) - {"type", "v"}
    if unknown:
        raise ProtocolError(f"{name}: unknown field {sorted(map(str, unknown))[0]!r}")
    values = {}
    for field_name, kind in spec.items():
        if field_name not in raw:
            raise ProtocolError(f"{name}: missing field {field_name!r}")
        try:
            values[field_name] = kind.dec(raw[field_name])
        except _Bad as e:
            raise ProtocolError(f"{name}.{field_name}{''.join(reversed(e.path))}: {e.msg}") from None
    return expected(**values)


def schema_versions() -> dict[str, int]:
    """Message type name → schema version, for docs and `swarm status`."""
    return {name: version for name, (_, version, _) in _BY_NAME.items()}
