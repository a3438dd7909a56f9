"""bench_skill: the minimizer on learned models, timed with the timer it is handed."""

from __future__ import annotations

import itertools
import math

import pytest

from swarm.skill.bench import bench_skill


def fake_timer():
    ticks = itertools.count()
    return lambda: next(ticks) / 1000  # one call = 1 ms


def test_small_run_returns_sane_numbers():
    row = bench_skill(seed=1, timer=fake_timer(), ticks=30)
    assert row["ticks"] == 30
    for key in ("median_ms", "p99_ms", "gap_median", "gap_p95", "gap_max", "within_5pct"):
        assert math.isfinite(row[key]), key
    assert row["median_ms"] == pytest.approx(1.0)  # lockstep: two timer reads per tick, nothing else
    assert row["evaluations_median"] > 0 and row["evaluations_max"] > 0
    assert row["gap_median"] >= -1e-9 and row["gap_max"] >= row["gap_p95"] >= row["gap_median"]
    assert 0.0 <= row["within_5pct"] <= 1.0
    assert sum(row["stages"].values()) == 30 and row["stages"]["fallback"] == 0
    assert row["stopped_by_deadline"] == 0


def test_budget_turns_on_the_deadline():
    # Every timer read advances 1 ms, so a 0.5 ms budget is spent at the first deadline check.
    row = bench_skill(seed=1, timer=fake_timer(), ticks=5, budget_s=0.0005)
    assert row["stopped_by_deadline"] == 5 and row["stages"]["grid"] == 5
    assert row["gap_median"] >= -1e-9
