"""`swarm learned`: what a run's robots learned, read from its files (a hand-written run dir)."""

from __future__ import annotations

import json

import pytest

from swarm import config
from swarm.errors import SwarmError
from swarm.experiment.learned import what_was_learned

SCENARIO = {"world": {"bases": [{"id": "red", "position": [-2.0, -3.0], "value": 20.0},
                                {"id": "black", "position": [0.0, 3.0], "value": 10000.0}]},
            "robots": [{"id": "r", "count": 2, "controller": "learning", "imitation": True}]}


def _run(tmp_path, deliveries, statuses=(), imports=None):
    (tmp_path / "config.toml").write_text(config.dumps_toml(SCENARIO))
    ev = [{"kind": "start", "t": 0.0}]
    ev += [{"kind": "delivered", "t": t, "robot": r, "base": b, "object": 0} for t, r, b in deliveries]
    (tmp_path / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in ev))
    (tmp_path / "summary.json").write_text(json.dumps({"sim_seconds": 600.0}))
    (tmp_path / "status.jsonl").write_text("".join(json.dumps(s) + "\n" for s in statuses))
    (tmp_path / "knowledge").mkdir()
    for robot, per in (imports or {}).items():
        ctl = {"imitation": {"counters": {"per_demonstrator": per}, "log": []}}
        (tmp_path / "knowledge" / f"{robot}.json").write_text(json.dumps({"robot": robot,
                                                                          "controller": ctl}))
    return tmp_path


def test_deliveries_over_time_share_of_the_best_base_and_imports(tmp_path):
    rd = _run(tmp_path, [(50, "r1", "red"), (150, "r1", "black"), (250, "r1", "red"),
                         (350, "r1", "black"), (599, "r1", "black"), (120, "r2", "red")],
              [{"id": "r1", "extra": {"regions": 2.0, "experience": 10.0}},
               {"id": "r1", "extra": {"regions": 4.0, "experience": 30.0, "imitation_attempts": 5.0,
                                      "imitation_traces": 9.0, "imitation_episodes": 2.0}}],
              {"r1": {"r2": 2}})
    d = what_was_learned(rd, bins=3)
    assert d["best_base"] == "black"
    assert [s["deliveries"] for s in d["spans"]] == [{"red": 2, "black": 1}, {"red": 1, "black": 1},
                                                     {"red": 0, "black": 1}]
    r1, r2 = d["robots"]["r1"], d["robots"]["r2"]
    assert r1["best_after_first"] == [2, 3] and r1["deliveries"] == {"red": 2, "black": 3}
    assert (r1["regions"], r1["experience"], r1["imitation_episodes"]) == (4, 30, 2)  # last status
    assert r1["imported_from"] == {"r2": 2} and r2["imported_from"] == {}
    assert r2["best_after_first"] is None and "regions" not in r2


def test_a_directory_that_is_not_a_run_is_named_in_one_line(tmp_path):
    with pytest.raises(SwarmError, match="no config.toml"):
        what_was_learned(tmp_path)
    rd = _run(tmp_path, [])
    (rd / "events.jsonl").write_text("{not json\n")
    with pytest.raises(SwarmError, match=r"events.jsonl:1: not a JSON line"):
        what_was_learned(rd)
    with pytest.raises(SwarmError, match="--bins"):
        what_was_learned(rd, bins=0)
