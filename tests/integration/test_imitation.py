"""The recognition example of §8.4.3 with real processes (router, world, three robot processes).

A scripted demonstrator approaches the ball, lifts it and carries it onto a raised platform
(configs/recognition.toml). Two observers only watch: i1 has "approach ball" and "approach
platform", i2 also "lift". Through the world's perception alone (pose and LED of d), i1 recognises
approach ball, a stretch it cannot explain, then approach platform (Fig. 8.7); i2 explains the
lifting in that stretch with its own lift skill (Fig. 8.8).
"""

from __future__ import annotations

import json

import pytest

from tests.integration.conftest import CONFIGS, events, swarm

pytestmark = pytest.mark.integration


def _log(run_dir, robot: str) -> list[dict]:
    return json.loads((run_dir / "knowledge" / f"{robot}.json").read_text())["controller"]["imitation"]["log"]


def _labels(entry: dict) -> list[str | None]:
    """The recognised timeline's labels with repeats collapsed."""
    out: list[str | None] = []
    for _, _, label in entry["timeline"]:
        if not out or out[-1] != label:
            out.append(label)
    return out


def test_an_observer_recognises_approach_gap_approach_and_with_a_lift_skill_the_lift(tmp_path):
    rd = tmp_path / "run"
    r = swarm("up", str(CONFIGS / "recognition.toml"), "--sim-seconds", "20", "--run-dir", str(rd),
              "--quiet")
    assert r.returncode == 0, r.stderr
    evs = events(rd)
    picked = next(e["t"] for e in evs if e["kind"] == "picked" and e["robot"] == "d")
    delivered = next(e["t"] for e in evs if e["kind"] == "delivered" and e["robot"] == "d")
    assert next(e for e in evs if e["kind"] == "delivered")["base"] == "platform"

    for robot in ("i1", "i2"):
        (entry,) = [e for e in _log(rd, robot) if e["t_end"] >= delivered]
        print(robot, [(round(a, 1), round(b, 1), lab) for a, b, lab in entry["timeline"]])
        labels = [lab for lab in _labels(entry) if lab is not None]
        assert labels[0] == "approach_object" and labels[-1] == "approach_platform", labels
        # the last approach to the platform starts after the ball was seized, and ends the trace
        last = [x for x in entry["timeline"] if x[2] == "approach_platform"][-1]
        assert last[0] >= picked and entry["traces"][-1][-1][3] == "approach_platform"
        assert len(entry["traces"]) >= 2, "the unexplained stretch splits the traces (Eq. 8.25)"

    lifts = {robot: [(a, b) for a, b, lab in _timeline(rd, robot, delivered) if lab == "lift_object"]
             for robot in ("i1", "i2")}
    assert lifts["i1"] == [], "i1 has no lift skill: the lifting is a gap"
    (a, b), = lifts["i2"]
    assert picked - 0.5 <= a < b <= picked + 1.5, "i2 recognises the lift right after the seizing"
    # between approaching the ball and carrying it, i1 sees only a gap where i2 sees the lift
    gap = [(x, y) for x, y, lab in _timeline(rd, "i1", delivered) if lab is None and x <= a and y >= b]
    assert gap, "i1's timeline has a gap where the lift happened"


def _timeline(rd, robot: str, delivered: float) -> list:
    (entry,) = [e for e in _log(rd, robot) if e["t_end"] >= delivered]
    return entry["timeline"]


def test_same_seed_same_recognitions(tmp_path):
    """Lockstep and one seed: the observers recognise and import exactly the same."""
    logs = []
    for name in ("a", "b"):
        rd = tmp_path / name
        r = swarm("up", str(CONFIGS / "recognition.toml"), "--sim-seconds", "20", "--seed", "5",
                  "--run-dir", str(rd), "--quiet")
        assert r.returncode == 0, r.stderr
        logs.append({robot: _log(rd, robot) for robot in ("i1", "i2")})
    assert logs[0] == logs[1] and logs[0]["i2"], "no recognition to compare"
