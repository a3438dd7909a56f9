from __future__ import annotations

import math

import pytest

from swarm.experiment.stats import mean_ci, welch


def test_confidence_interval_by_hand():
    # values 1..4: mean 2.5, sd 1.2910, sem 0.6455, t(0.975, 3) = 3.18245
    e = mean_ci([1.0, 2.0, 3.0, 4.0])
    assert e.mean == 2.5 and e.n == 4
    half = 3.182446305284263 * (math.sqrt(5 / 3) / 2)
    assert e.lo == pytest.approx(2.5 - half) and e.hi == pytest.approx(2.5 + half)


def test_nan_values_are_left_out_and_small_samples():
    assert mean_ci([1.0, math.nan, 3.0]).n == 2
    one = mean_ci([7.0])
    assert one.mean == 7.0 and math.isnan(one.lo)
    assert mean_ci([]).n == 0
    same = mean_ci([2.0, 2.0, 2.0])
    assert same.lo == same.hi == 2.0


def test_welch_difference_and_test():
    c = welch([1.0, 2.0, 3.0, 4.0], [2.0, 3.0, 5.0, 7.0])
    assert c.diff == pytest.approx(-1.75)
    assert c.p == pytest.approx(0.2327, abs=1e-4)
    assert c.lo == pytest.approx(-5.0843, abs=1e-3) and c.hi == pytest.approx(1.5843, abs=1e-3)
    assert not c.significant
    big = welch([10.0, 11.0, 10.5, 10.2], [1.0, 1.5, 0.8, 1.1])
    assert big.significant and big.lo > 0
