from __future__ import annotations

import json

import pytest

from swarm.robot import checkpoint as ck


def _save(path, t):
    ck.save(path, "r1", int(t * 10), t, {"strategies": [{"x": t}]}, {"mu": [t]})


def test_round_trip_keeps_the_previous_checkpoint(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    assert ck.load(path, "r1") is None
    _save(path, 1.0)
    _save(path, 2.0)
    got = ck.load(path, "r1")
    assert got.fallback is None and got.data["t"] == 2.0
    assert got.data["controller"] == {"strategies": [{"x": 2.0}]}
    assert json.loads(ck.previous(path).read_text())["t"] == 1.0
    assert not path.with_name("r1.json.tmp").exists()


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage", "delete"])
def test_a_damaged_checkpoint_falls_back_to_the_previous_one(tmp_path, damage):
    path = ck.path_for(tmp_path, "r1")
    _save(path, 1.0)
    _save(path, 2.0)
    text = path.read_text()
    if damage == "truncate":
        path.write_text(text[: len(text) // 2])
    elif damage == "flip":  # still valid JSON, another value: only the checksum tells
        path.write_text(text.replace('"t":2.0', '"t":3.0'))
    elif damage == "garbage":
        path.write_bytes(b"\xff\xfe\x00 not json")
    else:
        path.unlink()
    got = ck.load(path, "r1")
    assert got.data["t"] == 1.0 and got.path == ck.previous(path)
    assert got.fallback  # says why
    if damage == "flip":
        assert "checksum" in got.fallback


def test_both_damaged_is_an_error_naming_both(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    _save(path, 1.0)
    _save(path, 2.0)
    path.write_text("{")
    ck.previous(path).write_text("{")
    with pytest.raises(ck.CheckpointError, match="previous one too"):
        ck.load(path, "r1")
    ck.previous(path).unlink()
    with pytest.raises(ck.CheckpointError, match="no previous checkpoint"):
        ck.load(path, "r1")


def test_a_failed_write_keeps_the_old_checkpoints(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    _save(path, 1.0)
    _save(path, 2.0)
    before = (path.read_bytes(), ck.previous(path).read_bytes())
    path.with_name("r1.json.tmp").mkdir()  # the temporary file cannot be opened for writing
    with pytest.raises(ck.CheckpointWriteError, match="cannot write checkpoint"):
        _save(path, 3.0)
    assert (path.read_bytes(), ck.previous(path).read_bytes()) == before
    assert ck.load(path, "r1").data["t"] == 2.0


def test_other_robots_versions_and_formats_are_refused(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    _save(path, 1.0)
    with pytest.raises(ck.CheckpointError, match="belongs to robot"):
        ck.load(path, "r2")
    data = json.loads(path.read_text())
    v1 = {k: v for k, v in data.items() if k != "checksum"} | {"version": 1}
    path.write_text(json.dumps(v1))  # before checksums: still read
    assert ck.load(path, "r1").data["t"] == 1.0
    path.write_text(json.dumps(data | {"version": 99}))
    ck.previous(path).write_text(json.dumps({"format": "other"}))
    with pytest.raises(ck.CheckpointError, match="version 99"):
        ck.load(path, "r1")


def test_knowledge_that_is_not_plain_json_is_a_failed_write_not_a_crash(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    _save(path, 1.0)
    with pytest.raises(ck.CheckpointWriteError, match="not plain JSON"):
        ck.save(path, "r1", 20, 2.0, {"distances": {"r2": float("nan")}}, {})
    assert ck.load(path, "r1").data["t"] == 1.0
