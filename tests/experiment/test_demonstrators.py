from __future__ import annotations

import json

import pytest

from swarm import config
from swarm.errors import SwarmError
from swarm.experiment.demonstrators import aggregate, chance, report

SCENARIO = {"robots": [{"id": "wide", "count": 2, "controller": "learning", "imitation": True},
                       {"id": "narrow", "count": 2, "controller": "learning", "imitation": True,
                        "morphology": {"gripper_span": 0.16}}]}


def _experiment(tmp_path, imports: dict[str, dict[str, int]], imitatees: dict[str, str] | None = None):
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "c.toml").write_text(config.dumps_toml(SCENARIO))
    (tmp_path / "experiment.json").write_text(json.dumps({"name": "x", "conditions": {"c": {}}}))
    rd = tmp_path / "runs" / "c" / "seed-1"
    (rd / "knowledge").mkdir(parents=True)
    (rd / "summary.json").write_text(json.dumps({"completed": True}))
    for robot, per in imports.items():
        ctl = {"imitation": {"counters": {"per_demonstrator": per}, "log": []}}
        if imitatees is not None:
            ctl["demonstrator"] = {"imitatee": imitatees.get(robot), "distances": {}}
        (rd / "knowledge" / f"{robot}.json").write_text(json.dumps({"robot": robot, "controller": ctl}))
    return tmp_path


def test_imports_are_split_by_whether_the_demonstrator_is_built_alike(tmp_path):
    out = _experiment(tmp_path, {"wide1": {"wide2": 3, "narrow1": 1}, "narrow1": {"narrow2": 2, "wide1": 2}},
                      {"wide1": "wide2", "narrow1": "wide1"})
    res = aggregate(out)["conditions"]["c"]
    assert res["runs"][0]["imported"] == 8
    assert res["runs"][0]["alike_imports"] == pytest.approx(5 / 8)
    assert res["runs"][0]["alike_imitatees"] == pytest.approx(1 / 2)
    assert res["chance"] == pytest.approx(1 / 3)  # one alike robot among the three others
    md, csv = report(aggregate(out))
    assert "| c | 1 |" in md and csv.splitlines()[1].startswith("c,1,8,0.625,0.5")


def test_chance_and_errors(tmp_path):
    assert chance({"a": "x", "b": "x"}) == 1.0
    with pytest.raises(SwarmError, match="not an experiment directory"):
        aggregate(tmp_path)
