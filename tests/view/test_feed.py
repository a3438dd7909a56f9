"""`swarm view`'s feeds: a run directory followed as it is written, and the page's snapshot."""

from __future__ import annotations

import json

from swarm.view.feed import RunDirFeed, scene


def test_a_run_directory_is_followed_line_by_line_even_when_a_line_is_half_written(tmp_path):
    got = []
    feed = RunDirFeed(tmp_path)
    feed.on_record = lambda kind, rec: got.append((kind, rec))
    truth = {"tick": 10, "t": 1.0, "robots": [["r1", 0.5, 0.25, 0.0, 1.0]], "objects": []}
    line = json.dumps(truth) + "\n"
    with (tmp_path / "truth.jsonl").open("a") as f:
        f.write(line[:20])
        f.flush()
        assert feed.poll_once() == 0 and got == []  # half a line: nothing yet
        f.write(line[20:])
    ev = {"kind": "delivered", "t": 1.0, "robot": "r1", "base": "red", "wall": 123.0}
    (tmp_path / "events.jsonl").write_text(json.dumps(ev) + "\n")
    (tmp_path / "status.jsonl").write_text(json.dumps({"id": "r1", "t": 1.0, "extra": {}}) + "\n")
    assert feed.poll_once() == 3
    assert feed.poll_once() == 0  # nothing new: nothing twice
    kinds = sorted(k for k, _ in got)
    assert kinds == ["event", "status", "truth"]
    assert dict(got)["truth"] == truth and "wall" not in dict(got)["event"]
    snap = [k for k, _ in feed.snapshot()]
    assert snap == ["status", "event", "truth"]  # the last truth comes last: drawn over the rest


def test_scene_without_a_config_fits_itself():
    assert scene(None) == {"name": "", "arena": None, "bases": [], "robots": []}
