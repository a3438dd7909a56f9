"""Affordance validity in physics with real processes (router, world, five robot processes).

configs/affordances.toml: explorers of different morphologies (Tab. 9.2) test one object each
(push, seize, pull, lift); nothing is looked up — whether an object moves, stays in the jaws or
rises follows from the world's forces. A watcher that only looks judges another robot's tests
from what it sees of it (Eq. 9.2 for an observed robot)."""

from __future__ import annotations

import json

from tests.integration.conftest import CONFIGS, swarm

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
