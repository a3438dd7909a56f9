"""§9.7.3's episodes replayed on an affordance table (swarm/experiment/robustness.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarm.affordance.table import AFFORDANCES, AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.robustness import experiment, failure_rate, failures, replay, report


def _table() -> AffordanceTable:
    """me can seize and pull only the thin objects (even ids), push all, lift none; "like" the
    same; "unlike" can do everything with every object."""
    t = AffordanceTable()
    for o in range(9):
        mine = (o % 2 == 0, False, True, o % 2 == 0)
        for robot, values in (("me", mine), ("like", mine), ("unlike", (True,) * 4)):
            for a, v in zip(AFFORDANCES, values):
                t.record(robot, o, a, v)
    return t


def test_failures_count_what_the_demonstrator_can_and_the_imitator_cannot():
    demo = np.array([[1, 1, np.nan, 0], [1, 0, 1, 1]], dtype=float)
    own = np.array([[1, 0, 0, 0], [0, np.nan, 1, 0]], dtype=float)
    assert failures(demo, own) == 1 + 2
    # tried: (0,0) (0,1) (1,0) (1,3) [(1,2) succeeds too]; (1,1) unknown for me -> 3 of 5
    assert failure_rate(demo, own) == pytest.approx(3 / 5)


def test_choosing_by_affordance_networks_fails_less_than_choosing_at_random():
    t = _table()
    chosen = [sum(replay(t, "me", 36, 0.0, np.random.default_rng(s))[-5:]) for s in range(5)]
    random = [sum(replay(t, "me", 36, 0.0, np.random.default_rng(s), random_choice=True)[-5:])
              for s in range(5)]
    assert sum(chosen) == 0, "with all its own affordances known, me imitates like, who fails nowhere"
    assert sum(random) > 0
    with pytest.raises(SwarmError, match="no results of its own"):
        replay(t, "nobody")


def test_the_experiment_reads_run_directories_and_relates_to_the_first_episode(tmp_path):
    for seed in (1, 2):
        kdir = tmp_path / f"seed-{seed}" / "knowledge"
        kdir.mkdir(parents=True)
        knowledge = {"robot": "me", "controller": {"affordances": _table().to_dict()}}
        (kdir / "me.json").write_text(json.dumps(knowledge))
    result = experiment(sorted(tmp_path.glob("seed-*")), "me", episodes=10, fractions=(0.0, 0.35), repeats=3)
    assert set(result["summary"]) == {"0% unknown", "35% unknown", "random"}
    assert len(result["curves"]["random"]) == 2 * 3
    assert all(e.n >= 1 for e in result["summary"]["random"])
    first = [r[0] for r in result["curves"]["random"]]
    assert result["absolute"]["random"][0].mean == pytest.approx(sum(first) / len(first))
    md, _ = report(result)
    assert "The failure rates themselves" in md
