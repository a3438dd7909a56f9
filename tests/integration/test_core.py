"""The robot core (swarm/robot/core.py) without a bus: a `Robot` restored from its knowledge
knows everything it saved — strategy, imitation log and counters, affordance table, whom it
imitates and the distances — for the controllers that learn; the status and checkpoint grids
follow the robot's phase. Real PyBullet runs the robots (swarm.fleet.inproc)."""

from __future__ import annotations

import json

import pytest

from swarm import config as cfgmod
from swarm.experiment import spec
from swarm.fleet import inproc
from swarm.robot.core import Robot
from tests.integration.conftest import CONFIGS

pytestmark = pytest.mark.integration


def _roundtrip(data: dict) -> dict:
    return json.loads(json.dumps(data))


def _restored_equal(sc: cfgmod.Scenario, seed: int, run: inproc.InprocRun) -> list[str]:
    checked = []
    for rid, robot in run.robots.items():
        saved = _roundtrip(robot.knowledge())
        fresh = Robot(sc, rid, seed)
        fresh.restore(saved)
        assert _roundtrip(fresh.knowledge()) == saved, rid
        checked.append(rid)
    return checked


def test_a_learning_imitating_affordance_choosing_robot_restores_everything_it_saved():
    exp = spec.load(CONFIGS / "experiments" / "ch9_heterogeneous_imitation.toml")
    data = cfgmod.to_dict(exp.condition("affordance").scenario)
    for r in data["robots"]:
        r["affordance"]["explore_seconds"] = 40.0
    sc = cfgmod.from_dict(data)
    run = inproc.run(sc, 2, sim_seconds=120.0)  # past the affordance exploration
    k = run.robots[sc.robot_ids[0]].knowledge()["controller"]
    assert {"strategies", "imitation", "affordances", "demonstrator"} <= set(k)
    assert k["affordances"]["rows"]  # it has seen the others act on objects
    assert _restored_equal(sc, 2, run) == list(run.robots)


def test_explorers_restore_their_affordance_table():
    sc = cfgmod.load(CONFIGS / "affordances.toml")
    run = inproc.run(sc, 1, sim_seconds=60.0)
    assert _restored_equal(sc, 1, run)


def test_status_and_checkpoints_fall_on_each_robots_phase_of_the_grid():
    sc = cfgmod.load(CONFIGS / "ctf3.toml")
    seen: dict[str, list[tuple[float, bool, bool]]] = {}

    def on_start(robot: Robot) -> None:
        step = robot.step

        def spy(p, robot=robot):
            s = step(p)
            seen.setdefault(robot.id, []).append((p.t, s.status is not None, s.checkpoint))
            return s

        robot.step = spy

    inproc.run(sc, 3, sim_seconds=25.0, on_start=on_start)
    n = len(sc.robots)
    for i, rid in enumerate(sc.robot_ids):
        cfg = sc.robot(rid)
        status = [t for t, st, _ in seen[rid] if st]
        ckpt = [t for t, _, c in seen[rid] if c]
        assert status[0] == 0.0 and ckpt[0] == 0.0
        dt = sc.world.control_period
        for t in status[1:]:  # the first tick at or after (k + i/n) * period
            late = ((t / cfg.status_period - i / n + 1e-9) % 1.0) * cfg.status_period
            assert late < dt - 1e-9, (rid, t)
        assert len(status) == pytest.approx(25.0 / cfg.status_period, abs=1.5)
        assert len(ckpt) == pytest.approx(25.0 / cfg.checkpoint_period, abs=1.5)


def test_each_recognition_the_imitator_makes_comes_out_of_one_step():
    """Robot.step hands on each of the imitator's recognitions once (the robot process publishes
    it on robot/<id>/recognition for the view), as its log has it."""
    sc = cfgmod.load(CONFIGS / "demo.toml")
    got: dict[str, list] = {}

    def on_start(robot: Robot) -> None:
        step = robot.step

        def recording_step(p):
            out = step(p)
            got.setdefault(robot.id, []).extend(out.recognitions)
            return out
        robot.step = recording_step

    run = inproc.run(sc, 1, sim_seconds=300.0, on_start=on_start)
    assert got, "no recognition in 300 s"
    for rid, recs in got.items():
        log = list(run.robots[rid].controller.imitator.log)
        assert len(recs) == len(log)  # one each, none twice
        for rec, entry in zip(recs, log):
            assert (rec.robot, rec.demonstrator, rec.t_start, rec.t_end, rec.imported) == (
                rid, entry["demonstrator"], entry["t_start"], entry["t_end"], entry["imported"])
            assert [list(s) for s in rec.timeline] == [[a, b, lab or ""] for a, b, lab in entry["timeline"]]
