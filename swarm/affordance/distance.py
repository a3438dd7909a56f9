"""Distances between affordance networks and the choice of whom to imitate (§9.6, Eq. 9.9–9.34).

- D_struct (Eq. 9.9): the graph edit distance of Def. 9.3 reduced to affordance networks — the
  same labelled nodes in every network and one label for every edge — |C_1| + |C_2| - 2|C_o|.
- D_param (Eq. 9.17, 9.26, 9.27): each node is a point whose coordinates are P(A_i = T | ec_k) for
  the event combinations of its parents (Defs. 9.5, 9.6). Corresponding nodes with different
  parent sets are made comparable by extending both to the union of the parents (Defs. 9.8–9.10,
  Eq. 9.20: a probability does not change under conditions it is independent of); the distance
  is the Manhattan distance of the points, summed over the nodes. Comparable nodes (Def. 9.7)
  are the special case of equal parent sets.
- D_AN (Eq. 9.29) = eta D_struct + (1 - eta) D_param.
- Which rows the two networks of Eq. 9.29 are learned from, when robot m compares robots a and
  b from its table T^m (`compared_objects`): the thesis compares AN_a and AN_b "which robot R_1
  has built for all robots" (§9.7.2) and says no more. Ours, `objects = "shared"` (the
  default): both networks are learned on the rows of the objects *both* robots were seen
  exploring (at least one definite result for each; with clustering, those of the cluster), so
  that D_AN measures how differently the same objects served the two bodies and not which
  objects each happened to test (issue 19: "compare like with like"); Eq. 9.34's
  k_l ("the minimal amount of objects ... explored by both robots") reads the data the same way.
  The other reading, `objects = "own"` (each network from every row of its own robot, what this
  code did before issue 19), is kept as the option. With no shared object there is no distance.
- The imitatee (Eq. 9.31): argmin over the other robots of D_AN(AN_i, AN_m); beyond the thesis
  (§10.3) nobody when even the nearest is farther than an absolute threshold.
- Clustered (§9.7.4, Eq. 9.32–9.34): D^c = sum_l k_l / k D_AN(AN_{a,l}, AN_{b,l}) with
  k_l = min(|T_a,l|, |T_b,l|) (Eq. 9.34), the objects of cluster l both robots were seen
  exploring. Our choice: k = sum_l k_l, so the weights sum to 1 as "weighted by the amount of
  affordance data" says. Eq. 9.33 prints k = min_l (|T_a,l| + |T_b,l|): with it the weights
  do not sum to 1 and one small cluster inflates all of them (sizes (4, 0) and (6, 1) give
  k = 1 and weight 4). A cluster with k_l = 0 adds nothing; with no shared data at all D^c is
  undefined (nan), so such a robot is never the imitatee.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from swarm.affordance.network import AffordanceNetwork, all_assignments, combination_index
from swarm.affordance.table import AffordanceTable

READINGS = ("shared", "own")
"""Rows the networks of a compared pair are learned from (module docstring): the objects both
robots were seen exploring, or each robot's own."""


def d_struct(a: AffordanceNetwork, b: AffordanceNetwork) -> int:
    """Eq. 9.9: edges in one network and not in the other (direction counts)."""
    _same_nodes(a, b)
    return len(a.edges) + len(b.edges) - 2 * len(a.edges & b.edges)


def extended_point(net: AffordanceNetwork, node: str, parents: Sequence[str]) -> np.ndarray:
    """Def. 9.10: P(node = T | ec^ext_k) for every event combination of `parents` (a superset of
    the node's own, first most significant), Eq. 9.20's equality filling the added conditions."""
    own = net.parents.get(node, ())
    missing = set(own) - set(parents)
    if missing:
        raise ValueError(f"{node}: extension to {list(parents)} lacks its parents {sorted(missing)}")
    ext = all_assignments(len(parents))
    k = combination_index(ext[:, [list(parents).index(u) for u in own]])
    return np.asarray(net.p_true[node], dtype=float)[k]


def d_param_node(a: AffordanceNetwork, b: AffordanceNetwork, node: str) -> float:
    """Eq. 9.17 / 9.26: Manhattan distance of a node's (extended) points in two networks."""
    order = {n: i for i, n in enumerate(a.names)}
    parents = sorted(set(a.parents.get(node, ())) | set(b.parents.get(node, ())), key=order.__getitem__)
    return float(np.abs(extended_point(a, node, parents) - extended_point(b, node, parents)).sum())


def d_param(a: AffordanceNetwork, b: AffordanceNetwork) -> float:
    """Eq. 9.27: the sum of the corresponding nodes' parameter distances."""
    _same_nodes(a, b)
    return float(sum(d_param_node(a, b, n) for n in a.names))


def d_an(a: AffordanceNetwork, b: AffordanceNetwork, eta: float = 0.5) -> float:
    """Eq. 9.29: eta D_struct + (1 - eta) D_param."""
    if not 0.0 <= eta <= 1.0:
        raise ValueError(f"eta must lie in [0, 1], got {eta}")
    return eta * d_struct(a, b) + (1.0 - eta) * d_param(a, b)


def compared_objects(table: AffordanceTable, a: str, b: str, objects: str = "shared",
                     within: Iterable[int] | None = None) -> tuple[list[int], list[int]]:
    """The objects whose rows go into a's and b's networks when they are compared by D_AN
    (module docstring): with "shared" the same list twice, those both were seen exploring; with
    "own" each robot's own. `within` (a cluster's objects) restricts both."""
    if objects not in READINGS:
        raise ValueError(f"objects must be one of {', '.join(READINGS)}, got {objects!r}")
    ids_a, _ = table.rows(a, within)
    ids_b, _ = table.rows(b, within)
    if objects == "own":
        return ids_a, ids_b
    both = sorted(set(ids_a) & set(ids_b))
    return both, list(both)


def d_clustered(a: Sequence[AffordanceNetwork], b: Sequence[AffordanceNetwork],
                sizes_a: Sequence[int], sizes_b: Sequence[int], eta: float = 0.5) -> float:
    """Eq. 9.32: the cluster-weighted distance of two robots, one network per cluster each;
    `sizes_*[l]` is |T_{*,l}|, how many objects of cluster l the robot was seen exploring."""
    if not (len(a) == len(b) == len(sizes_a) == len(sizes_b)):
        raise ValueError("one network and one size per cluster for both robots")
    k_l = [min(sa, sb) for sa, sb in zip(sizes_a, sizes_b)]  # Eq. 9.34
    k = sum(k_l)  # Eq. 9.33 as we read it (module docstring)
    if k <= 0:
        return float("nan")
    return float(sum(kl / k * d_an(na, nb, eta) for na, nb, kl in zip(a, b, k_l) if kl > 0))


def choose_imitatee(own: str, distances: Mapping[str, float], threshold: float = float("inf")) -> str | None:
    """Eq. 9.31: the robot (not `own`) nearest in D_AN; None if there is none or if even the
    nearest is farther than `threshold` (§10.3, beyond the thesis). Ties go to the smaller id."""
    others = sorted((d, rid) for rid, d in distances.items() if rid != own and np.isfinite(d))
    if not others or others[0][0] > threshold:
        return None
    return others[0][1]


def _same_nodes(a: AffordanceNetwork, b: AffordanceNetwork) -> None:
    if set(a.names) != set(b.names):
        raise ValueError(f"networks over different affordances: {sorted(a.names)} vs {sorted(b.names)}")
