"""Transition heuristic (§5.5.1, Eq. 5.23-5.26): split a region whose greedy traces disagree.

For the greedy action a = pi(s), every successor s' in succ_a(s) has the value
Q(s, a, s') = gamma (r + V(s')) + lambda rho (Eq. 5.23). If raw states were wrongly grouped,
these values spread out; the spread is measured by

    QVar = sum_{s'} P(s'|s, a) (Qbar - Q(s, a, s'))^2 / (V_max^abs)^2          (Eq. 5.25)

and the region is split when QVar > theta_TV (Eq. 5.26). The split clusters the greedy traces
(each trace: an observation of s where a was executed) by the Q(s, a, s') of its successor, so
traces with similar Q go together, and makes one region per cluster; the other observations of
s go to the nearest cluster (Eq. 5.22).

Choices where the thesis is open:
- Qbar is the P-weighted mean, the mean that makes Eq. 5.25 a variance.
- V_max^abs = max_s |V(s)| over all regions; while it is 0 (nothing learned yet) QVar is
  undefined and nothing is split.
- Clustering is 1-D KMeans on the traces' Q values with k = min(`split_clusters`, number of
  distinct values), `n_init` fixed and the seed drawn from the generator passed in (0 if none),
  so a run is reproducible.
- As for the failure heuristic, at least `min_split_visits` greedy traces and fewer than
  `max_regions` regions are required.
"""

from __future__ import annotations

import numpy as np
from sklearn.cluster import KMeans

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Proposal, Split, splittable_action
from swarm.strategy.model import RegionModel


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

    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """Split `region` by clusters of Q(s, a, s') over its greedy traces, or None."""
        a = splittable_action(model, region, self.min_visits, self.max_regions)
        if a is None:
            return None
        value, succ, q = qvar(model, region, a)
        if value <= self.theta_tv:
            return None
        traces = model.traces(region, a)
        after = model.abstraction.regions_of(traces + 1)
        trace_q = q[np.searchsorted(np.asarray(succ), after)]
        k = min(self.clusters, len(np.unique(trace_q)))
        if k < 2:
            return None
        seed = int(rng.integers(2**31 - 1)) if rng is not None else 0
        labels = KMeans(n_clusters=k, n_init=self.n_init, random_state=seed).fit_predict(
            trace_q.reshape(-1, 1))
        groups = tuple(traces[labels == j] for j in range(k) if np.any(labels == j))
        if len(groups) < 2:
            return None
        return Split(region, groups, f"QVar {value:.3f} of action {a} over {len(succ)} successors")
