"""Transition heuristic (§5.5.1, Eq. 5.23-5.26): split a region whose greedy traces disagree.

For the greedy action a = pi(s), every successor s' in succ_a(s) has the value
Q(s, a, s') = gamma (r + V(s')) + lambda rho (Eq. 5.23). If raw states were wrongly grouped,
these values spread out; the spread is measured by

    QVar = sum_{s'} P(s'|s, a) (Qbar - Q(s, a, s'))^2 / (V_max^abs)^2          (Eq. 5.25)

and the region is split when QVar > theta_TV (Eq. 5.26). The split clusters the greedy traces
(each trace: an observation of s where a was executed) by the Q(s, a, s') of its successor, so
traces with similar Q go together, and makes one region per cluster; the other observations of
s go to the nearest cluster (Eq. 5.22).

Reading of Eq. 5.24-5.25 (`transition_q`). §5.5.1 says "the variance of the values for
Q(s, a, s') calculated for all the greedy traces belonging to the same region". By default
("trace") every greedy trace i has its own value from its own duration d_i, reward r_i and
reward rate rho_i and the value of the region it reached:

    Q_i = e^{-beta d_i} (r_i + V(s'_i)) + (1 - e^{-beta d_i}) / beta * rho_i        (Eq. 5.23)

and QVar is their mean squared deviation over V_max^abs^2. Grouped by successor this is exactly
Eq. 5.25's sum over s' weighted by P(s'|s, a), with each successor's own spread added. The other
reading ("successor") puts Eq. 5.23's *mean* statistics per successor into Eq. 5.25: it cannot see
traces that differ in reward but end in the same region — a carry that delivers 10,000 and an
empty-handed drive to the same base — and it is 0 while there is only one region, so a learner
whose first region the failure heuristic does not split never splits at all (measured: one region
after 2,400 s, and the toy SMDP of tests/strategy/test_carry.py).

Choices where the thesis is open:
- Qbar is the P-weighted mean (the mean over the traces), the mean that makes Eq. 5.25 a variance.
- V_max^abs = max_s |V(s)| over all regions; while it is 0 (nothing learned yet) QVar is
  undefined and nothing is split.
- Clustering is 1-D KMeans on the traces' Q values (each trace's own, or its successor's
  mean) with k = min(`split_clusters`, number of distinct values), `n_init` fixed and the
  seed drawn from the generator passed in (0 if none), so a run is reproducible.
- As for the failure heuristic, at least `min_split_visits` greedy traces and fewer than
  `max_regions` regions are required.
"""

from __future__ import annotations

import numpy as np
from sklearn.cluster import KMeans

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Proposal, Split, splittable_action
from swarm.strategy.model import RegionModel


def trace_values(model: RegionModel, traces: np.ndarray) -> np.ndarray:
    """Q_i of Eq. 5.23 for each trace (row id) from its own outcome and V of its successor."""
    d, r, rho, _ = model.experience.outcomes(traces)
    succ = model.abstraction.regions_of(traces + 1)
    values, init = model.sweeping.values, model.sweeping.initial_q
    regions, where = np.unique(succ, return_inverse=True)
    v = np.array([values.get(int(s2), init) for s2 in regions], dtype=float)[where]
    beta = model.smdp.beta
    g = np.exp(-beta * np.asarray(d, dtype=float))
    return g * (np.asarray(r, dtype=float) + v) + (1.0 - g) / beta * np.asarray(rho, dtype=float)


def trace_qvar(model: RegionModel, region: int, action: int) -> tuple[float, np.ndarray, np.ndarray]:
    """(QVar over the greedy traces, their ids, their Q_i) for `action` in `region`."""
    traces = model.traces(region, action)
    q = trace_values(model, traces)
    vmax = max((abs(v) for v in model.sweeping.values.values()), default=0.0)
    if len(q) < 2 or vmax == 0.0:
        return 0.0, traces, q
    return float(np.mean((q.mean() - q) ** 2)) / vmax**2, traces, q


def qvar(model: RegionModel, region: int, action: int) -> tuple[float, list[int], np.ndarray]:
    """(QVar of Eq. 5.25, succ_a(s), Q(s, a, s') per successor) for `action` in `region`."""
    succ = model.smdp.successors(region, action)
    values, init = model.sweeping.values, model.sweeping.initial_q
    q = np.array([model.smdp.q_transition(region, action, s2, values, init) for s2 in succ])
    if len(succ) < 2:
        return 0.0, succ, q
    vmax = max((abs(v) for v in values.values()), default=0.0)
    if vmax == 0.0:
        return 0.0, succ, q
    p = np.array([model.smdp.p(s2, region, action) for s2 in succ])
    qbar = float(p @ q)
    return float(p @ (qbar - q) ** 2) / vmax**2, succ, q


class TransitionHeuristic:
    """Eq. 5.26: split s when QVar({Q(s, pi(s), s')}) > theta_TV, by clustering its traces."""

    name = "transition"

    def __init__(self, config: StrategyConfig) -> None:
        self.theta_tv = config.theta_tv
        self.min_visits = config.min_split_visits
        self.max_regions = config.max_regions
        self.clusters = config.split_clusters
        self.n_init = config.kmeans_n_init
        self.per_trace = config.transition_q == "trace"

    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """Split `region` by clusters of Q(s, a, s') over its greedy traces, or None."""
        a = splittable_action(model, region, self.min_visits, self.max_regions)
        if a is None:
            return None
        if self.per_trace:
            value, traces, trace_q = trace_qvar(model, region, a)
            if value <= self.theta_tv:
                return None
            what = f"{len(traces)} traces"
        else:
            value, succ, q = qvar(model, region, a)
            if value <= self.theta_tv:
                return None
            traces = model.traces(region, a)
            after = model.abstraction.regions_of(traces + 1)
            trace_q = q[np.searchsorted(np.asarray(succ), after)]
            what = f"{len(succ)} successors"
        k = min(self.clusters, len(np.unique(trace_q)))
        if k < 2:
            return None
        seed = int(rng.integers(2**31 - 1)) if rng is not None else 0
        labels = KMeans(n_clusters=k, n_init=self.n_init, random_state=seed).fit_predict(
            trace_q.reshape(-1, 1))
        groups = tuple(traces[labels == j] for j in range(k) if np.any(labels == j))
        if len(groups) < 2:
            return None
        return Split(region, groups, f"QVar {value:.3f} of action {a} over {what}")
