"""The world's latency histogram against exact percentiles (pure: no bus, no physics)."""

from __future__ import annotations

import numpy as np
import pytest

from world.process import LatencyHistogram, latency_counters


def test_percentiles_are_within_a_bin_of_the_exact_ones():
    rng = np.random.default_rng(3)
    xs = rng.lognormal(np.log(0.006), 0.3, size=20000)  # seconds, around 6 ms
    h = LatencyHistogram()
    for x in xs:
        h.add(float(x))
    assert h.n == len(xs) and h.max == xs.max()
    for q in (50, 90, 99):
        exact = np.percentile(xs, q, method="inverted_cdf")
        assert h.percentile(q) == pytest.approx(exact, rel=0.012)  # one bin is 1.16 %


def test_memory_does_not_grow_and_extremes_are_kept():
    h = LatencyHistogram()
    size = h.counts.nbytes
    for x in (0.0, 1e-9, 0.005, 500.0):
        h.add(x)
    assert h.counts.nbytes == size and h.n == 4 and h.max == 500.0
    assert h.percentile(100) == 500.0  # never above the largest seen


def test_counters_in_milliseconds():
    h = LatencyHistogram()
    assert latency_counters(h)["latency_n"] == 0.0
    for _ in range(10):
        h.add(0.010)
    c = latency_counters(h, applied=12, stale=2)
    assert c["latency_n"] == 10 and c["latency_max_ms"] == pytest.approx(10.0)
    assert c["latency_p50_ms"] == pytest.approx(10.0, rel=0.012)
    assert c["applied_commands"] == 12 and c["stale_commands"] == 2
