"""Split groups cut into connected parts: a choice where §5.5 is open, and why we make it.

split(s, l_1, ..., l_n) (§5.5) makes one region per list l_i, and Eq. 5.22 gives every other
observation of s to the nearest new region. The heuristics build the lists from outcomes, not
places: the failure heuristic (Eq. 5.27) puts every observation where the greedy action failed
into one list, the transition heuristic (Eq. 5.26) every trace with a similar Q(s, a, s'). When
one list holds observations from far-apart places (bumping into the north wall and into the
east wall; a cell next to the start and one next to the goal whose successors happened to have
similar values early on), its region is a union of distant patches that share one value and
one greedy action. We traced the L-maze of Fig. 5.5 (tests/strategy/test_maze.py) failing
this way: a region holding (1, 0) near the start and (8, 0) near the goal kept a value inflated
by its rare successor next to the goal, its neighbour's greedy action led back into it (a
2-cycle), and QVar (Eq. 5.25, weighted by P) stayed far below theta_TV, so nothing split it.

So each list is first cut into its connected parts, and each part becomes a region: two
observations of a list are connected when their (scaled, as in the abstraction) distance is at
most the cut, the larger of `gap` times the median nearest-neighbour distance between the
list's distinct observations and `extent` times the diagonal of their bounding box
(single-linkage clustering, by scipy's cKDTree and connected_components); a part of fewer than
`min_part` observations joins its nearest larger part. A continuous cloud stays one part
(no gap wider than a quarter of its extent; stray outliers join the rest), patches separated
by a wide gap become separate regions.

Measured on the mazes (tests/strategy/test_maze.py, 40 episodes, §7.2 defaults, seeds 0-15):
shortest path in 14/16 (6 x 5) and 12/16 (10 x 8) with gap 1.5, extent 0.25, min_part 2;
without the cut about 20/24 and 10/24. With gap alone (no extent, no min_part) the 10 x 8 maze
did a little better (21/24) but a stuck ctf1 robot with manual skills split its continuous
observations into 56 regions instead of 6 (11 with the extent rule). On ctf1 with learned
skills (seeds 3 and 4, 2,000 s) the cut changed neither the deliveries (4 vs 3, 1 vs 1) nor
the regions much (11 vs 10, 9 vs 6).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def connected_parts(points: np.ndarray, gap: float, extent: float = 0.0,
                    min_part: int = 1) -> np.ndarray:
    """Labels 0..k-1 of the connected parts of `points` (n, d); all 0 if gap <= 0 or fewer than
    3 distinct points. Parts of fewer than `min_part` points (outliers of a cloud) join the
    part of their nearest point among the larger parts."""
    points = np.asarray(points, dtype=float)
    labels = np.zeros(len(points), dtype=int)
    if gap <= 0 or len(points) < 3:
        return labels
    distinct, inverse = np.unique(points, axis=0, return_inverse=True)
    if len(distinct) < 3:
        return labels
    tree = cKDTree(distinct)
    d, _ = tree.query(distinct, k=2)
    cut = max(gap * float(np.median(d[:, 1])),
              extent * float(np.linalg.norm(np.ptp(distinct, axis=0))))
    _, parts = connected_components(tree.sparse_distance_matrix(tree, cut, output_type="coo_matrix"),
                                    directed=False)
    labels = parts[inverse.ravel()]
    sizes = np.bincount(labels)
    big = sizes >= min_part
    if big.sum() <= 1:
        return np.zeros(len(points), dtype=int)
    small = ~big[labels]
    if small.any():
        _, j = cKDTree(points[~small]).query(points[small])
        labels[small] = labels[~small][j]
    _, labels = np.unique(labels, return_inverse=True)  # renumber 0..k-1
    return labels.ravel()


def split_groups(groups: Sequence[np.ndarray], observations_of, gap: float,
                 extent: float = 0.0, min_part: int = 1) -> tuple[np.ndarray, ...]:
    """Every group of observation ids cut into its connected parts (`observations_of(ids)` gives
    their scaled observations), in the order of the groups and of the parts' first members."""
    out: list[np.ndarray] = []
    for g in groups:
        g = np.asarray(g)
        parts = (connected_parts(observations_of(g), gap, extent, min_part) if len(g)
                 else np.zeros(0, dtype=int))
        _, first = np.unique(parts, return_index=True)
        out.extend(g[parts == parts[i]] for i in sorted(first))
    return tuple(out)



def outcome_classes(failed: np.ndarray, rewards: np.ndarray,
                    successors: np.ndarray | None = None) -> np.ndarray:
    """An interaction's outcome for the split test: failed (0), succeeded with a transition
    reward > 0 (1) or without (2), and, if given, the region it led to (what the transition
    heuristic splits on)."""
    failed = np.asarray(failed, dtype=bool)
    kind = np.where(failed, 0, np.where(np.asarray(rewards, dtype=float) > 0, 1, 2))
    if successors is None:
        return kind
    return 3 * np.asarray(successors, dtype=np.int64) + kind


def region_evidence(side: np.ndarray, actions: np.ndarray, outcomes: np.ndarray) -> float:
    """p-value that the outcomes of every action are the same on every side of a cut: per
    action a table side x outcome of its interactions, the chi-square statistics (no
    continuity correction) and degrees of freedom of the tables that have two rows and two
    columns summed (independent tables), and the sum's upper tail. 1.0 if no table counts."""
    from scipy.stats import chi2, chi2_contingency

    stat, dof = 0.0, 0
    for a in np.unique(actions):
        mine = actions == a
        rows, r_idx = np.unique(side[mine], return_inverse=True)
        cols, c_idx = np.unique(outcomes[mine], return_inverse=True)
        if len(rows) < 2 or len(cols) < 2:
            continue
        table = np.zeros((len(rows), len(cols)))
        np.add.at(table, (r_idx, c_idx), 1)
        res = chi2_contingency(table, correction=False)
        stat += float(res.statistic)
        dof += int(res.dof)
    return float(chi2.sf(stat, dof)) if dof else 1.0


def supported_groups(groups: Sequence[np.ndarray], observations_of, depth: int,
                     min_leaf: int, alpha: float = 1e-3,
                     leaf_fraction: float = 0.1,
                     region: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                     ) -> tuple[np.ndarray, ...]:
    """The groups as far as the observations can tell them apart: a decision tree of at most
    `depth` levels (scikit-learn's CART, leaves of at least `min_leaf` observations and of
    `leaf_fraction` of them) learns the
    group of each grouped observation from the observation, and each observation goes to the
    group its leaf predicts. Groups no leaf predicts vanish, so a partition the observations do
    not support (a stochastic outcome spread over the same places) collapses to fewer groups,
    and a supported one becomes a cut along the observations' axes (holding an object or not:
    the distance to the object is 0 or not). The re-drawn groups must also explain the original
    ones: a chi-square test of independence (scipy) between the two must reject at `alpha`;
    else one group is returned (a tree finds some cut in any noise: the leaf size and the test
    keep it from taking one; a test on held-out halves was too weak with the 10-20 traces a young
    region has). With `region` = (ids, actions, outcome classes) of all the region's
    interactions, a cut the proposal's own groups do not support may still be supported by all
    of them (`region_evidence`): a cut a region turns on (holding an object or not) shows in
    every action's outcomes, so the evidence of the other actions adds to that of the proposing
    one. Measured (ch8 alone, seed 2, 3,000 s): the robots make about 300 decisions, their
    regions hold 10-30 interactions per action, and 94-214 proposals per robot were rejected on
    the proposing action's traces alone while holding and not stayed mixed; with the region's
    evidence 58-148, P_f's exploration fell from 48 % to 33 % of the decisions and the share of
    black after the first black delivery rose from 47 % to 65 % (seed 3: 58 % to 64 %).
    depth <= 0 returns the groups unchanged."""
    from scipy.stats import chi2_contingency
    from sklearn.tree import DecisionTreeClassifier

    groups = [np.asarray(g) for g in groups if len(g)]
    if depth <= 0 or len(groups) < 2:
        return tuple(groups)
    ids = np.concatenate(groups)
    labels = np.repeat(np.arange(len(groups)), [len(g) for g in groups])
    tree = DecisionTreeClassifier(max_depth=int(depth), min_samples_leaf=max(1, int(min_leaf)),
                                  random_state=0)
    x = observations_of(ids)
    tree.set_params(min_samples_leaf=max(1, int(min_leaf), int(np.ceil(leaf_fraction * len(ids)))))
    predicted = tree.fit(x, labels).predict(x)
    used = np.unique(predicted)
    if len(used) < 2:
        return (ids,)
    table = np.zeros((len(used), len(groups)))
    np.add.at(table, (np.searchsorted(used, predicted), labels), 1)
    table = table[:, table.sum(axis=0) > 0]
    if min(table.shape) >= 2 and chi2_contingency(table).pvalue <= alpha:
        return tuple(ids[predicted == j] for j in used)
    if region is not None:
        r_ids, r_actions, r_outcomes = region
        if region_evidence(tree.predict(observations_of(r_ids)), r_actions, r_outcomes) <= alpha:
            return tuple(ids[predicted == j] for j in used)
    return (ids,)
