"""Aggregation over seeds: mean with a Student-t 95 % interval; Welch's test between conditions.

All statistics come from scipy.stats. NaN values (a seed that never reached an episode index)
are left out; an interval needs at least two values.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class Estimate:
    """Mean of n values with its confidence interval (lo, hi); NaN bounds when n < 2."""

    mean: float
    lo: float
    hi: float
    n: int

    def text(self, digits: int = 3) -> str:
        if self.n == 0:
            return "n/a"
        if self.n < 2 or math.isnan(self.lo):
            return f"{self.mean:.{digits}g} (n = {self.n})"
        return f"{self.mean:.{digits}g} [{self.lo:.{digits}g}, {self.hi:.{digits}g}] (n = {self.n})"


def mean_ci(values: Sequence[float], confidence: float = 0.95) -> Estimate:
    """Mean and Student-t confidence interval of the finite values."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    n = len(x)
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    m = float(x.mean())
    if n < 2:
        return Estimate(m, math.nan, math.nan, 1)
    sem = stats.sem(x)
    if sem == 0:
        return Estimate(m, m, m, n)
    lo, hi = stats.t.interval(confidence, n - 1, loc=m, scale=sem)
    return Estimate(m, float(lo), float(hi), n)


@dataclass(frozen=True)
class Comparison:
    """Difference of means a - b with its Welch confidence interval and Welch's t-test."""

    a: Estimate
    b: Estimate
    diff: float
    lo: float
    hi: float
    t: float
    p: float
    df: float

    @property
    def significant(self) -> bool:
        return self.p < 0.05


def welch(a: Sequence[float], b: Sequence[float], confidence: float = 0.95) -> Comparison:
    """Welch's unequal-variance t-test of a against b, with the interval of a - b."""
    xa = np.asarray([v for v in a if math.isfinite(v)], dtype=float)
    xb = np.asarray([v for v in b if math.isfinite(v)], dtype=float)
    ea, eb = mean_ci(xa, confidence), mean_ci(xb, confidence)
    if len(xa) < 2 or len(xb) < 2:
        return Comparison(ea, eb, ea.mean - eb.mean, math.nan, math.nan, math.nan, math.nan,
                          math.nan)
    if xa.var() == 0 and xb.var() == 0:  # no spread at all: the test is undefined
        d = ea.mean - eb.mean
        return Comparison(ea, eb, d, d, d, math.inf if d else math.nan, 0.0 if d else 1.0,
                          math.nan)
    with warnings.catch_warnings():  # nearly identical samples: scipy warns, the result stands
        warnings.simplefilter("ignore", RuntimeWarning)
        res = stats.ttest_ind(xa, xb, equal_var=False)
    ci = res.confidence_interval(confidence)
    return Comparison(ea, eb, float(xa.mean() - xb.mean()), float(ci.low), float(ci.high),
                      float(res.statistic), float(res.pvalue), float(res.df))
