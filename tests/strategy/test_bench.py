"""bench_strategy measures observe + act with the timer it is handed (the layer has no clock)."""

from __future__ import annotations

import itertools

from swarm.strategy.bench import bench_strategy


def test_bench_uses_the_given_timer_and_holds_the_size():
    ticks = itertools.count()
    fake = lambda: next(ticks) / 1000  # noqa: E731 - one tick = 1 ms
    (row,) = bench_strategy(sizes=(150,), seed=1, timer=fake, steps=40)
    assert row["size"] == 150 and row["steps"] == 40 and row["experience"] == 150
    for key in ("median_ms", "p99_ms", "max_ms"):
        assert abs(row[key] - 1.0) < 1e-9, key  # one tick per step
    assert row["regions"] >= 1
