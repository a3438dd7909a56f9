"""Affordance validity in physics with real processes (router, world, five robot processes).

configs/affordances.toml: explorers of different morphologies (Tab. 9.2) test one object each
(push, seize, pull, lift); nothing is looked up — whether an object moves, stays in the jaws or
rises follows from the world's forces. A watcher that only looks judges another robot's tests
from what it sees of it (Eq. 9.2 for an observed robot)."""

from __future__ import annotations

import json

import pytest

from tests.integration.conftest import CONFIGS, swarm

pytestmark = pytest.mark.integration

T, F, U = 1.0, 0.0, None  # table rows: T, F, untested or ⊥


def _table(run_dir, robot: str) -> dict:
    return json.loads((run_dir / "knowledge" / f"{robot}.json").read_text())["controller"]["affordances"]


def _row(table: dict, robot: str, obj: int) -> dict[str, float | None]:
    return dict(zip(table["affordances"], table["rows"][robot][str(obj)]))


def _unknown(table: dict, robot: str, obj: int) -> set[str]:
    return {a for r, o, a, _ in table["unknown"] if r == robot and o == obj}


def test_morphology_decides_the_affordances_and_failed_preconditions_are_unknown(tmp_path):
    rd = tmp_path / "run"
    r = swarm("up", str(CONFIGS / "affordances.toml"), "--sim-seconds", "45", "--run-dir", str(rd), "--quiet")
    assert r.returncode == 0, r.stderr

    weak = _row(_table(rd, "weak"), "weak", 0)  # 0.3 kg motor, 5 kg object
    assert weak["pushable"] == F and weak["seizable"] == T, weak

    narrow_t = _table(rd, "narrow")  # 0.16 m jaws, 0.24 m cube
    narrow = _row(narrow_t, "narrow", 1)
    assert narrow["seizable"] == F and narrow["pushable"] == T, narrow
    # it could not hold the cube, so lifting and pulling it could not be tested
    assert narrow["liftable"] is U and narrow["pullable"] is U
    assert {"liftable", "pullable"} <= _unknown(narrow_t, "narrow", 1)

    loose = _row(_table(rd, "loose"), "loose", 2)  # 1 kg closing force, 5 kg object, strong motor
    assert loose["seizable"] == T and loose["pullable"] == F and loose["liftable"] == F, loose

    able = _row(_table(rd, "able"), "able", 3)  # default robot, light object
    assert able == {"seizable": T, "liftable": T, "pushable": T, "pullable": T}

    watcher = _table(rd, "watcher")
    assert _row(watcher, "able", 3) == able, "the watcher sees what able found out"
    assert "watcher" not in watcher["rows"], "a watcher that explores nothing has no row of its own"


def _end(run_dir) -> dict:
    return [json.loads(line) for line in (run_dir / "events.jsonl").read_text().splitlines()][-1]


def test_exploration_ends_when_every_robot_has_tried_every_object_it_can_reach(tmp_path):
    """§9.7.2: "the exploration phase stops after each robot has investigated each object": with
    --until-explored both engines end on the same tick, once every explorer has run its sequence
    on every object it saw (the watcher explores nothing: done from the start), well before the
    cap; a cap shorter than that ends the run first, and says so."""
    ends = {}
    for engine in ("fleet", "inproc"):
        rd = tmp_path / engine
        more = ("--engine", "inproc") if engine == "inproc" else ("--quiet",)
        r = swarm("up", str(CONFIGS / "affordances.toml"), "--until-explored", "--sim-seconds", "300",
                  "--run-dir", str(rd), *more)
        assert r.returncode == 0, r.stdout + r.stderr
        end = _end(rd)
        assert end["kind"] == "end" and end["detail"]["explored"] == 1.0, end
        assert end["t"] < 100.0, "it ends by the rule, not at the cap"
        ends[engine] = end["tick"]
        for robot in ("weak", "narrow", "loose", "able"):
            k = json.loads((rd / "knowledge" / f"{robot}.json").read_text())["controller"]
            seen = {o["id"] for o in k["objects"]}
            assert seen and {int(o) for o, n in k["explored"].items() if n >= 1} == seen, robot
            assert robot in k["affordances"]["rows"], robot
    assert ends["fleet"] == ends["inproc"]
    capped = tmp_path / "capped"
    r = swarm("up", str(CONFIGS / "affordances.toml"), "--until-explored", "--sim-seconds", "10",
              "--run-dir", str(capped), "--engine", "inproc")
    assert r.returncode == 0, r.stdout + r.stderr
    end = _end(capped)
    assert end["detail"]["explored"] == 0.0 and end["tick"] == 100
