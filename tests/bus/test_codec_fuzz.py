"""Fuzzing the codec (issue 8): whatever bytes arrive, decode raises nothing but ProtocolError, and
what it accepts is a valid message that encodes back to an equal one. Three generators per message
type: raw bytes, mutations of a valid payload (bit flips, truncation, splices), and well-formed
msgpack maps with the right type tag and random field values (which reach the field checks).
1,000 examples per generator and type, three payloads per mutation example: 25,000 inputs."""

from __future__ import annotations

import msgpack
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarm.bus import codec
from swarm.errors import ProtocolError
from tests.bus.test_codec import MESSAGES

TYPES = [type(m) for m in MESSAGES]
FUZZ = settings(max_examples=1000, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

scalars = (st.none() | st.booleans() | st.integers(-2**64, 2**64 - 1)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=40) | st.binary(max_size=40))


def containers(inner):
    keys = st.text(max_size=8) | st.integers()
    return st.lists(inner, max_size=6) | st.dictionaries(keys, inner, max_size=6)


values = st.recursive(scalars, containers, max_leaves=30)


def check(data: bytes, cls: type) -> None:
    try:
        msg = codec.decode(data, cls)
    except ProtocolError:
        return
    assert isinstance(msg, cls)
    assert codec.decode(codec.encode(msg), cls) == msg


def _pack(obj) -> bytes | None:
    try:
        return msgpack.packb(obj, use_bin_type=True)
    except (OverflowError, TypeError, ValueError):
        return None


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
@FUZZ
@given(data=st.binary(max_size=600))
def test_random_bytes(cls, data):
    check(data, cls)


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
@FUZZ
@given(cuts=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=6),
       truncate=st.integers(0, 10_000), splice=st.binary(max_size=20))
def test_mutated_payloads(msg, cuts, truncate, splice):
    b = bytearray(codec.encode(msg))
    for pos, byte in cuts:
        b[pos % len(b)] = byte
    mid = truncate % (len(b) + 1)
    check(bytes(b), type(msg))
    check(bytes(b[:mid]), type(msg))
    check(bytes(b[:mid]) + splice + bytes(b[mid:]), type(msg))


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
@FUZZ
@given(data=st.data())
def test_well_formed_maps_with_random_fields(msg, data):
    good = msgpack.unpackb(codec.encode(msg), raw=False)
    raw = dict(good)
    for key in data.draw(st.lists(st.sampled_from(sorted(good)), max_size=4, unique=True)):
        action = data.draw(st.sampled_from(["replace", "drop", "nest"]))
        if action == "replace":
            raw[key] = data.draw(values)
        elif action == "drop":
            raw.pop(key, None)
        elif isinstance(raw.get(key), list) and raw[key]:
            i = data.draw(st.integers(0, len(raw[key]) - 1))
            raw[key] = [*raw[key][:i], data.draw(values), *raw[key][i + 1:]]
    if data.draw(st.booleans()):
        raw[data.draw(st.text(max_size=6))] = data.draw(values)
    payload = _pack(raw)
    if payload is not None:
        check(payload, type(msg))
