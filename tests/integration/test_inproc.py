"""The in-process engine is the fleet's run: `swarm up --engine inproc` and `swarm up` (a router,
a world process and one process per robot) give, for the same scenario and seed, the same
`events.jsonl` (wall fields aside), the same knowledge checkpoints and the same statuses.
`swarm debug` replays through the same `swarm.fleet.inproc.run`."""

from __future__ import annotations

import json
import tomllib

import pytest

from swarm import config as cfgmod
from tests.integration.conftest import CONFIGS, events, summary, swarm, without_wall

pytestmark = pytest.mark.integration


def _status(rd) -> dict:
    out = {}
    for line in (rd / "status.jsonl").read_text().splitlines():
        st = json.loads(line)
        out[(st["id"], st["tick"])] = st
    return out


def _knowledge(rd) -> dict:
    return {p.name: json.loads(p.read_text()) for p in sorted((rd / "knowledge").glob("*.json"))}


def _both(tmp_path, config, seconds: float, *more: str) -> tuple:
    fleet, mine = tmp_path / "fleet", tmp_path / "inproc"
    r = swarm("up", str(config), "--seed", "4", "--sim-seconds", str(seconds), "--run-dir",
              str(fleet), "--quiet", *more, timeout=400)
    assert r.returncode == 0, r.stdout + r.stderr
    r = swarm("up", str(config), "--seed", "4", "--sim-seconds", str(seconds), "--run-dir",
              str(mine), "--engine", "inproc", *more, timeout=400)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "run completed" in r.stdout
    return fleet, mine


def _same_run(fleet, mine) -> None:
    a, b = without_wall(events(fleet)), without_wall(events(mine))
    assert a == b
    assert {e["kind"] for e in a} >= {"start", "end", "picked", "delivered"}
    assert _knowledge(fleet) == _knowledge(mine)
    # statuses are telemetry (lossy on the bus): every one the fleet wrote is the engine's
    sf, sm = _status(fleet), _status(mine)
    assert len(sf) > 10 and set(sf) <= set(sm)
    assert all(sf[k] == sm[k] for k in sf)
    s1, s2 = summary(fleet), summary(mine)
    for key in ("completed", "ticks", "sim_seconds", "deliveries", "seed"):
        assert s1[key] == s2[key], key
    assert s2["engine"] == "inproc" and (mine / "config.toml").read_text() == (
        fleet / "config.toml").read_text()


def test_scripted_ctf3_inproc_equals_the_fleet(tmp_path):
    fleet, mine = _both(tmp_path, CONFIGS / "ctf3.toml", 300.0)
    _same_run(fleet, mine)


def test_learning_and_imitating_ctf3_inproc_equals_the_fleet(tmp_path):
    learner = {"controller": "learning", "skills": "scripted", "imitation": True}
    data = cfgmod.merge(
        tomllib.loads((CONFIGS / "ctf3.toml").read_text()),
        {"robots": [{"id": "r", "count": 4, **learner}, {"id": "b", "count": 2, **learner}]})
    path = tmp_path / "learning.toml"
    path.write_text(cfgmod.dumps_toml(data))
    fleet, mine = _both(tmp_path, path, 300.0)
    _same_run(fleet, mine)
    k = _knowledge(mine)["r1.json"]["controller"]
    assert k["strategies"][0]["labels"] and "imitation" in k


def test_a_run_stopped_by_its_episodes_counts_the_last_delivery_as_the_fleet_does(tmp_path):
    # the run ends on the tick of the robot's last delivery, before the robot has seen it: the
    # summary counts the world's events (it counted the robot's own, one short)
    fleet, mine = _both(tmp_path, CONFIGS / "ctf1.toml", 300.0, "--episodes", "3")
    assert summary(fleet)["deliveries"] == summary(mine)["deliveries"] == {
        "total": 3, "per_robot": {"r1": 3}, "per_base": {"yellow": 3}}
    assert without_wall(events(fleet)) == without_wall(events(mine))


def test_inproc_refuses_what_needs_a_fleet(tmp_path):
    r = swarm("up", str(CONFIGS / "ctf3.toml"), "--engine", "inproc", "--realtime",
              "--sim-seconds", "5", "--run-dir", str(tmp_path / "a"))
    assert r.returncode != 0 and "--realtime needs the fleet engine" in r.stderr
    r = swarm("up", str(CONFIGS / "ctf3.toml"), "--engine", "warp", "--run-dir", str(tmp_path / "b"))
    assert r.returncode != 0 and "--engine: 'warp' is not an engine" in r.stderr


def test_the_wire_codec_changes_nothing_of_a_learning_imitating_run():
    """inproc hands perceptions and commands over as they are: through msgpack (roundtrip) the
    run is the same, event for event and in every robot's knowledge."""
    from swarm.fleet import inproc

    sc = cfgmod.load(CONFIGS / "demo.toml")
    runs = [inproc.run(sc, 4, sim_seconds=150.0, roundtrip=rt) for rt in (True, False)]
    assert [json.dumps(r.knowledge(), sort_keys=True) for r in runs[0].robots.values()] == [
        json.dumps(r.knowledge(), sort_keys=True) for r in runs[1].robots.values()]
    assert runs[0].events == runs[1].events and any(e.kind == "delivered" for e in runs[0].events)
    assert runs[0].commands == runs[1].commands
