"""The in-process run (`swarm.fleet.inproc`, what `swarm debug` replays) is the fleet's run: the
same scenario and seed give the same world events, tick for tick, as `swarm up` with a router,
a world process and one process per learning robot."""

from __future__ import annotations

import json
import tomllib

import pytest

from swarm import config as cfgmod
from swarm.fleet import inproc
from tests.integration.conftest import CONFIGS, events, swarm

pytestmark = pytest.mark.integration

KINDS = ("picked", "dropped", "delivered", "respawned")


def test_inproc_gives_the_fleets_events_and_knowledge(tmp_path):
    data = cfgmod.merge(
        tomllib.loads((CONFIGS / "ctf3.toml").read_text()),
        {"robots": [{"id": "r", "count": 2, "controller": "learning"},
                    {"id": "b", "count": 1, "target_base": "best"}]})
    path = tmp_path / "mixed.toml"
    path.write_text(cfgmod.dumps_toml(data))
    rd = tmp_path / "run"
    r = swarm("up", str(path), "--seed", "4", "--sim-seconds", "120", "--run-dir", str(rd), "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    fleet = [(e["kind"], e["tick"], e["robot"], e["object"], e["base"])
             for e in events(rd) if e["kind"] in KINDS]
    run = inproc.run(cfgmod.load(path), 4, sim_seconds=120.0)
    mine = [(e.kind, e.tick, e.robot, e.object, e.base) for e in run.events if e.kind in KINDS]
    assert len(fleet) > 5
    assert mine == fleet
    for rid in ("r1", "r2"):
        saved = json.loads((rd / "knowledge" / f"{rid}.json").read_text())
        strategy = run.robots[rid].controller.strategies[0]
        st = saved["controller"]["strategies"][0]
        assert len(st["labels"]) == len(strategy.model.experience.ids())
