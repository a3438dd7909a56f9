from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.experiment.metrics import (
    episodes,
    holding_dimension,
    holding_separation,
    homogeneity,
    per_index,
    run_totals,
)

VALUES = {"red": 20.0, "yellow": 20.0, "black": 10000.0}
BASES = ["red", "yellow", "black"]


def ev(kind, t, robot="", base="", **detail):
    return {"kind": kind, "tick": int(round(t * 10)), "t": t, "robot": robot, "object": 0,
            "base": base, "detail": detail, "wall": 123.0}


LOG = [
    ev("start", 0.0),
    ev("picked", 3.0, "a"),
    ev("dropped", 4.0, "a", slipped=1),
    ev("delivered", 10.0, "a", "red"),
    ev("late", 12.0, "b"),
    ev("delivered", 15.0, "b", "black"),
    ev("delivered", 25.0, "a", "black"),
    ev("delivered", 40.0, "b", "black"),
    ev("delivered", 41.0, "ghost", "red"),  # not a robot of the run: ignored
    ev("end", 50.0),
]


def test_episode_durations_rewards_and_failures():
    eps = episodes(LOG, VALUES, ["a", "b"])
    assert [(e.robot, e.index, e.duration, e.base, e.reward) for e in eps] == [
        ("a", 1, 10.0, "red", 20.0), ("b", 1, 15.0, "black", 10000.0),
        ("a", 2, 15.0, "black", 10000.0), ("b", 2, 25.0, "black", 10000.0)]
    assert [e.drops for e in eps] == [1, 0, 0, 0]
    assert [e.late for e in eps] == [0, 1, 0, 0]
    assert eps[0].reward_rate == 2.0


def test_episodes_start_when_the_task_does():
    # a's task begins at 12 s (after an exploration phase): its delivery at 10 s and the slip at
    # 4 s belong to no episode, its first episode runs 12 -> 25 s; b has no phase
    eps = episodes(LOG, VALUES, ["a", "b"], task_start={"a": 12.0})
    assert [(e.robot, e.index, e.start, e.duration, e.drops) for e in eps] == [
        ("b", 1, 0.0, 15.0, 0), ("a", 1, 12.0, 13.0, 0), ("b", 2, 15.0, 25.0, 0)]


def test_status_extras_are_taken_from_the_last_status_before_the_delivery():
    statuses = [{"id": "a", "t": 5.0, "extra": {"regions": 2.0}},
                {"id": "a", "t": 9.0, "extra": {"regions": 3.0}},
                {"id": "a", "t": 11.0, "extra": {"regions": 9.0}}]
    eps = episodes(LOG, VALUES, ["a", "b"], statuses)
    assert eps[0].extra == {"regions": 3.0} and eps[1].extra == {}


def test_homogeneity_extremes_and_between():
    assert homogeneity([5, 0, 0]) == pytest.approx(1.0)
    assert homogeneity([2, 2, 2]) == pytest.approx(0.0)
    # H([1/2, 1/2, 0]) = ln 2, H_max = ln 3
    assert homogeneity([1, 1, 0]) == pytest.approx(1 - math.log(2) / math.log(3))
    assert math.isnan(homogeneity([0, 0, 0]))


def test_per_index_means_and_shares():
    eps = episodes(LOG, VALUES, ["a", "b"])
    m = per_index(eps, BASES)
    assert m["index"] == [1, 2]
    assert m["time"] == [12.5, 20.0]
    assert m["share_black"] == [0.5, 1.0] and m["share_red"] == [0.5, 0.0]
    assert m["homogeneity"][1] == pytest.approx(1.0)
    assert m["homogeneity"][0] == pytest.approx(1 - math.log(2) / math.log(3))
    assert m["reward_rate"][0] == pytest.approx((2.0 + 10000 / 15) / 2)
    assert math.isnan(per_index(eps, BASES, max_index=3)["time"][2])


def test_run_totals():
    eps = episodes(LOG, VALUES, ["a", "b"])
    t = run_totals(eps, BASES, ["a", "b"], 50.0)
    assert t["deliveries"] == 4 and t["reward"] == 30020.0
    assert t["reward_per_s"] == pytest.approx(30020.0 / 100.0)
    assert t["share_black"] == 0.75 and t["share_yellow"] == 0.0


def test_experience_and_regions_per_episode_come_from_the_status():
    statuses = [{"id": "a", "t": 9.0, "extra": {"regions": 3.0, "experience": 40.0}},
                {"id": "b", "t": 14.0, "extra": {"regions": 5.0, "experience": 60.0}}]
    m = per_index(episodes(LOG, VALUES, ["a", "b"], statuses), BASES)
    assert m["regions"][0] == 4.0 and m["experience"][0] == 50.0
    assert math.isnan(per_index(episodes(LOG, VALUES, ["a", "b"]), BASES)["regions"][0])


def test_share_of_the_best_base_after_the_first_visit_and_the_late_reward_rate():
    from swarm.experiment.metrics import best_after_first

    log = [ev("start", 0.0)]
    bases = ["red", "black", "red", "black", "black", "yellow"]  # a: first black at episode 2
    log += [ev("delivered", 10.0 * (i + 1), "a", b) for i, b in enumerate(bases)]
    log += [ev("delivered", 5.0 * (i + 1), "b", "red") for i in range(30)]  # b never finds it
    eps = episodes(log, VALUES, ["a", "b"])
    assert best_after_first([e for e in eps if e.robot == "a"], "black") == (2, 4)
    assert best_after_first([e for e in eps if e.robot == "b"], "black") == (0, 0)
    t = run_totals(eps, BASES, ["a", "b"], 150.0, VALUES)
    assert t["best_after_first"] == pytest.approx(0.5)  # a's 2 of 4; b has no first visit
    assert t["late_reward_per_s"] == pytest.approx(20.0 / 5.0)  # only b reached episode 26
    assert "best_after_first" not in run_totals(eps, BASES, ["a", "b"], 150.0)


def test_share_of_the_best_base_in_the_first_ten_deliveries():
    log = [ev("start", 0.0)]
    a = ["red", "black", "red", "red", "red", "red", "red", "red", "red", "black", "black", "black"]
    log += [ev("delivered", 10.0 * (i + 1), "a", b) for i, b in enumerate(a)]  # 2 of the first 10
    log += [ev("delivered", 5.0 * (i + 1), "b", "yellow") for i in range(4)]  # 0 of 4
    t = run_totals(episodes(log, VALUES, ["a", "b"]), BASES, ["a", "b"], 150.0, VALUES)
    assert t["best_first_ten"] == pytest.approx((0.2 + 0.0) / 2)


def test_late_time_per_episode_is_the_mean_of_episodes_25_to_30():
    """§7.4's pushes 25-30 (issue 17): episode k of robot a lasts k seconds."""
    log = [ev("start", 0.0)]
    t = 0.0
    for k in range(1, 31):
        t += k
        log.append(ev("delivered", t, "a", "red"))
    totals = run_totals(episodes(log, VALUES, ["a"]), BASES, ["a"], t)
    assert totals["late_episode_time"] == pytest.approx(sum(range(25, 31)) / 6)
    short = run_totals(episodes(log[:20], VALUES, ["a"]), BASES, ["a"], t)
    assert math.isnan(short["late_episode_time"])


def test_holding_separation_counts_the_experience_in_regions_of_one_kind():
    # d_q (column 2) is 0 while holding; region 0: 10 holding, region 1: 9 free + 1 holding,
    # region 2: 5 and 5 (mixed)
    d_q = [0.0] * 10 + [1.0] * 9 + [0.0] + [0.0] * 5 + [2.0] * 5
    obs = np.column_stack([np.ones(30), np.zeros(30), d_q, np.zeros(30)])
    labels = np.array([0] * 10 + [1] * 10 + [2] * 10)
    assert holding_separation(obs, labels, 2) == pytest.approx(20 / 30)
    assert holding_separation(obs, np.zeros(30, dtype=int), 2) == 0.0  # one region: 15 of 30
    assert math.isnan(holding_separation(obs[:0], labels[:0], 2))
    assert holding_dimension("collect_deliver", False) == 0
    assert holding_dimension("push", True) == 2 and holding_dimension("push", False) is None
