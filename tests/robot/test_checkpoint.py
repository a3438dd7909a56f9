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


@pytest.mark.parametrize("bad", [[[0.5, 1.0], [float("nan"), 2.0]], [1.0, float("inf")],
                                 {"rows": ((1.0, float("-inf")),)}])
def test_a_nan_or_infinity_deep_in_the_training_rows_is_refused(tmp_path, bad):
    # orjson would write them as null: the check is ours
    path = ck.path_for(tmp_path, "r1")
    with pytest.raises(ck.CheckpointWriteError, match="not plain JSON"):
        ck.save(path, "r1", 1, 0.1, {"models": bad}, {})
    assert not path.exists()


def test_finite_numbers_whose_sum_overflows_are_kept(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    ck.save(path, "r1", 1, 0.1, {"x": [1e308, 1e308, None, 2]}, {"mu": [0.5]})
    assert ck.load(path, "r1").data["controller"] == {"x": [1e308, 1e308, None, 2]}


def test_version_2_checkpoints_are_still_verified(tmp_path):
    # version 2 summed the json module's canonical text; a flipped value is still caught
    path = ck.path_for(tmp_path, "r1")
    data = {"format": ck.FORMAT, "version": 2, "robot": "r1", "tick": 10, "t": 1.0,
            "controller": {"q": [1e-05, 0.1]}, "motivation": {}}
    data["checksum"] = ck.checksum(data)
    path.parent.mkdir()
    path.write_text(json.dumps(data))
    assert ck.load(path, "r1").data["controller"] == {"q": [1e-05, 0.1]}
    path.write_text(json.dumps(data | {"t": 2.0}))
    with pytest.raises(ck.CheckpointError, match="checksum"):
        ck.load(path, "r1")


def test_the_file_is_the_canonical_body_with_its_checksum(tmp_path):
    path = ck.path_for(tmp_path, "r1")
    ck.save(path, "r1", 3, 0.3, {"b": 1, "a": [0.25]}, {"mu": [1.0]})
    data = json.loads(path.read_text())
    assert data["version"] == 3 and data["checksum"] == ck.checksum(data)
    assert path.read_bytes().startswith(b'{"controller":{"a":[0.25],"b":1},"format":')


def test_an_integer_too_large_for_json_is_a_failed_write(tmp_path):
    # the finite check sums lists; an int past a float's range must not crash it
    path = ck.path_for(tmp_path, "r1")
    with pytest.raises(ck.CheckpointWriteError, match="not plain JSON"):
        ck.save(path, "r1", 1, 0.1, {"x": [10**400, 1.0]}, {})
