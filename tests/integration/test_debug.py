"""`swarm debug`: an in-process replay with real PyBullet that records every decision."""

from __future__ import annotations

import json

import pytest

from tests.integration.conftest import CONFIGS, swarm

pytestmark = pytest.mark.integration


def test_debug_records_every_decision_and_summarises_per_robot(tmp_path):
    out, summ = tmp_path / "decisions.jsonl", tmp_path / "summary.json"
    exp = CONFIGS / "experiments" / "ch8_three_bases.toml"
    r = swarm("debug", str(exp), "--condition", "alone", "--seed", "2", "--sim-seconds", "60",
              "--robot", "r1", "--robot", "b2", "--out", str(out), "--json", str(summ))
    assert r.returncode == 0, r.stdout + r.stderr
    recs = [json.loads(line) for line in out.read_text().splitlines()]
    assert recs and {x["robot"] for x in recs} == {"r1", "b2"}
    first = recs[0]
    assert first["action"].startswith("approach_") and len(first["q"]) == 4
    assert first["d"] > 0 and first["t"] <= 60.0
    s = json.loads(summ.read_text())
    assert s["best_base"] == "black" and set(s["robots"]) == {"r1", "r2", "r3", "r4", "b1", "b2"}
    assert "carries" in s["robots"]["r1"] and "carries" not in s["robots"]["r2"]


def test_debug_names_a_wrong_condition_or_robot_in_one_line():
    exp = CONFIGS / "experiments" / "ch8_three_bases.toml"
    r = swarm("debug", str(exp), "--condition", "nope")
    assert r.returncode == 2 and r.stderr.startswith("error: --condition: 'nope'")
    r = swarm("debug", str(CONFIGS / "ctf3.toml"), "--robot", "zz", "--sim-seconds", "1")
    assert r.returncode == 2 and "--robot: no robot 'zz'" in r.stderr
