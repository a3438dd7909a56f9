"""§9.7.3's episodes replayed on an affordance table (swarm/experiment/robustness.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarm.affordance.table import AFFORDANCES, AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.robustness import (
    distances,
    experiment,
    failure_rate,
    failures,
    per_run,
    replay,
    report,
)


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
    # one value per exploration run, not per replay
    assert all(e.n == 2 for e in result["absolute"]["random"])
    assert [len(c) for c in result["per_run"]["random"]] == [10, 10]
    md, _ = report(result)
    assert "The failure rates themselves" in md
    assert "over 2 independent exploration runs (each run's value: the mean of its 3 replays)" in md


def test_a_pair_is_compared_on_the_objects_both_were_seen_exploring():
    """me explored eight small objects and twelve big ones that offer it nothing; like, built as
    me, was seen only on the small ones; unlike on all, but it pushes none of the small."""
    small = [[o % 2 == 0, o % 2 == 0, True, o % 2 == 0] for o in range(8)]
    own = np.array(small + [[0] * 4] * 12, dtype=float)
    like = own.copy()
    like[8:] = np.nan
    unlike = own.copy()
    unlike[:8, 2] = 0
    groups = [list(range(20))]
    shared = distances(own, {"like": like, "unlike": unlike}, groups)
    assert shared["like"] == pytest.approx(0.0) and shared["unlike"] > 0.5
    mine = distances(own, {"like": like, "unlike": unlike}, groups, objects="own")
    assert mine["like"] > mine["unlike"], "each from its own rows, like's missing big objects count"
    # nothing revealed of me's own yet: no distance
    assert distances(np.full_like(own, np.nan), {"like": like}, groups) == {}
    with pytest.raises(SwarmError, match="objects must be one of"):
        replay(_table(), "me", objects="all")


def test_an_episode_with_no_success_to_fail_at_counts_as_no_failure_and_is_reported(tmp_path):
    t = _table()
    for o in range(9):
        for a in AFFORDANCES:
            t.record("useless", o, a, False)
    rates = replay(t, "me", 20, 0.0, np.random.default_rng(1), random_choice=True)
    assert any(np.isnan(r) for r in rates), "useless, drawn at random, has nothing to imitate"
    curve, empty = per_run([rates, [0.5] * 20])
    assert empty == sum(np.isnan(rates)) and not np.isnan(curve).any()
    k = int(np.flatnonzero(np.isnan(rates))[0])
    assert curve[k] == pytest.approx(0.25), "counted as 0 beside the other replay's 0.5"
    dropped, _ = per_run([rates, [0.5] * 20], "drop")
    assert dropped[k] == pytest.approx(0.5)
    assert np.isnan(per_run([[np.nan], [np.nan]], "drop")[0][0])
    with pytest.raises(SwarmError, match="'zero' or 'drop'"):
        per_run([rates], "skip")
    kdir = tmp_path / "seed-1" / "knowledge"
    kdir.mkdir(parents=True)
    (kdir / "me.json").write_text(json.dumps({"robot": "me", "controller": {"affordances": t.to_dict()}}))
    result = experiment([tmp_path / "seed-1"], "me", episodes=20, fractions=(0.0,), repeats=2)
    n, total = result["empty"]["random"]
    assert 0 < n < total == 2 * 20
    assert f"| random | {n} | {total} |" in report(result)[0]
