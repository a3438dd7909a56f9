"""Affordance networks and how they are learned (§9.2.1, §9.5, Def. 9.1, Eq. 9.4, 9.5).

An affordance network AN = (G, Theta) is a Bayesian network over binary random variables
A_j in {T, F}, one per affordance Lambda_j (§9.5). Its data are the rows of Eq. 9.5: one per
object, one column per affordance, each T (1), F (0) or unknown (nan: "⊥", or never tested).

Learning is Friedman's alternating model selection EM (§9.2.1, [76]): structure and parameters
are learned together from incomplete data. pgmpy has the pieces but not the loop (its
`ExpectationMaximization` fills latent *columns*, not scattered unknowns), so the loop is here:
- E-step: the current network's posterior over the completions of each row. With p binary
  affordances every row is consistent with some of the 2^p full assignments, so the expected
  sufficient statistics are one weight per assignment (vectorised, exact; p is small, 4 in §9.7).
- M-step 1, structure: the DAG with the best BIC on those expected counts (`ExpectedBIC`, a pgmpy
  structure score: pgmpy's BIC reads unweighted rows, ours computes the same score from the
  weights). Up to `EXACT_UP_TO` affordances the search is exact over orderings (`_structure`
  says why); beyond, pgmpy's hill climbing from the current structure.
- M-step 2, parameters: the K2 posterior means (one pseudo-count per state) on the expected
  counts, in closed form; pgmpy's `DiscreteBayesianEstimator` gives the same numbers, slower
  (`pgmpy_parameters`, held equal by a test). Why K2: it reproduces the thesis' numbers —
  Fig. 9.5 has P(A_1) = 0.6 "instead of 2/3" for two T of three objects, (2 + 1) / (3 + 2);
  Fig. 9.9's 0.17 and 0.60 are 1/6 and 3/5.
- Repeat until the structure is unchanged and no parameter moves more than `tol` (ours), at most
  `max_iter` times.
- Starts (ours): EM runs twice, from the network without edges (K2 marginals of the known
  values) and from the structure of the complete rows, and keeps the result with the better BIC
  of the known values (`observed_bic`, unknowns summed out). From the empty start alone EM stays
  in a chain where the truth has a v-structure once many rows are incomplete: on
  A1 -> A3 <- A2, A3 -> A4 (200 rows, 20 samples) the exact network came out 18 / 13 / 8 / 0
  times at 0 / 10 / 20 / 35 % unknown and the right skeleton 20 / 17 / 18 / 13 times; with both
  starts 18 / 16 / 12 / 1 and 20 / 19 / 20 / 16 (measured; tests/affordance/test_network.py).
  At 35 % almost every row is incomplete (1 - 0.65^4 = 82 %); the thesis, too, finds its choice
  near random there (§9.7.3).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

TRUE, FALSE = 1.0, 0.0
UNKNOWN = float("nan")
"""Validity values in the rows of Eq. 9.5: T, F and ⊥ (also: never tested)."""


@dataclass(frozen=True)
class AffordanceNetwork:
    """AN = (G, Theta) of §9.5: parents of each affordance and P(A_i = T | ec_{i,k}) (Def. 9.5).

    `p_true[name][k]` is the probability for the k-th event combination of the parents, in the
    order of `parents[name]` with the first parent the most significant bit (k = 0: all F)."""

    names: tuple[str, ...]
    parents: Mapping[str, tuple[str, ...]]
    p_true: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        for n in self.names:
            pa = self.parents.get(n, ())
            stray = [u for u in pa if u not in self.names or u == n]
            if stray:
                raise ValueError(f"{n}: parents {stray} are not other affordances of the network")
            if len(self.p_true[n]) != 2 ** len(pa):
                raise ValueError(f"{n}: {len(self.p_true[n])} probabilities for {len(pa)} parents")

    @property
    def edges(self) -> frozenset[tuple[str, str]]:
        """C of Def. 9.4: (parent, child) label pairs."""
        return frozenset((u, v) for v in self.names for u in self.parents.get(v, ()))

    def log_joint(self, assignments: np.ndarray) -> np.ndarray:
        """log P(a) for full 0/1 assignments (M, p), columns in the order of `names`."""
        a = np.asarray(assignments, dtype=np.int64)
        col = {n: i for i, n in enumerate(self.names)}
        out = np.zeros(len(a))
        for n in self.names:
            k = combination_index(a[:, [col[u] for u in self.parents.get(n, ())]])
            p = np.clip(np.asarray(self.p_true[n], dtype=float)[k], 1e-12, 1 - 1e-12)
            out += np.where(a[:, col[n]] == 1, np.log(p), np.log1p(-p))
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"names": list(self.names), "parents": {n: list(self.parents.get(n, ())) for n in self.names},
                "p_true": {n: [float(x) for x in self.p_true[n]] for n in self.names}}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> AffordanceNetwork:
        names = tuple(data["names"])
        return cls(names, {n: tuple(data["parents"].get(n, ())) for n in names},
                   {n: np.asarray(data["p_true"][n], dtype=float) for n in names})


def combination_index(bits: np.ndarray) -> np.ndarray:
    """Index k of each row's event combination (N, l) of 0/1, first column most significant."""
    bits = np.asarray(bits, dtype=np.int64)
    if bits.ndim == 1:
        bits = bits[None, :]
    weights = 2 ** np.arange(bits.shape[1] - 1, -1, -1, dtype=np.int64)
    return bits @ weights if bits.shape[1] else np.zeros(len(bits), dtype=np.int64)


def all_assignments(p: int) -> np.ndarray:
    """The 2^p full assignments (2^p, p), in the order of `combination_index`."""
    return np.array(list(itertools.product((0, 1), repeat=p)), dtype=np.int64).reshape(2 ** p, p)


def expected_counts(network: AffordanceNetwork, rows: np.ndarray) -> np.ndarray:
    """E-step: the expected number of rows with each full assignment (2^p,), Eq. 9.4's samples
    with every unknown value spread over T and F by the network's posterior."""
    rows = np.asarray(rows, dtype=float)
    patterns = all_assignments(rows.shape[1])
    consistent = ((rows[:, None, :] == patterns[None]) | np.isnan(rows)[:, None, :]).all(axis=2)
    log_joint = network.log_joint(patterns)
    w = np.where(consistent, np.exp(log_joint - log_joint.max())[None, :], 0.0)
    return (w / w.sum(axis=1, keepdims=True)).sum(axis=0)


def local_bic(patterns: np.ndarray, weights: np.ndarray, i: int, parents: Sequence[int]) -> float:
    """BIC of node i with `parents` (column indices) on expected counts: the weighted
    log-likelihood minus (log N / 2) times its 2^|parents| free parameters."""
    counts = np.zeros((2, 2 ** len(parents)))
    np.add.at(counts, (patterns[:, i], combination_index(patterns[:, list(parents)])), weights)
    totals = counts.sum(axis=0, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        ll = np.where(counts > 0, counts * np.log(counts / totals), 0.0).sum()
    return float(ll - 0.5 * np.log(max(weights.sum(), 1.0)) * counts.shape[1])


def _expected_bic(names: Sequence[str], patterns: np.ndarray, weights: np.ndarray):
    """`local_bic` as a pgmpy structure score, for pgmpy's hill climbing (module docstring)."""
    import pandas as pd
    from pgmpy.structure_score import BIC

    col = {n: i for i, n in enumerate(names)}

    class ExpectedBIC(BIC):
        def _local_score(self, variable: str, parents: tuple[str, ...]) -> float:
            return local_bic(patterns, weights, col[variable], [col[u] for u in parents])

    frame = pd.DataFrame(patterns, columns=list(names))
    return ExpectedBIC(frame, state_names={n: [0, 1] for n in names}), frame


EXACT_UP_TO = 6
"""Up to this many affordances the structure step is exact (all orderings); beyond it, hill climbing."""


def _structure(names: Sequence[str], patterns: np.ndarray, weights: np.ndarray,
               start: AffordanceNetwork) -> dict[str, tuple[str, ...]]:
    """M-step 1: the structure with the best BIC on the expected counts.

    For up to `EXACT_UP_TO` affordances exactly: for every ordering each node takes its best
    parent set among the nodes before it (`local_bic`, cached; the score pgmpy's hill climbing
    gets), and the best ordering wins (ties: the first in `itertools.permutations` order, fewer
    parents first). Why not pgmpy's hill climbing here: from the empty graph it adds a
    v-structure's edges the wrong way round and then needs an extra edge — on A1 -> A3 <- A2,
    A3 -> A4 with 200 complete rows it found the network 7 times in 20 (measured). Above
    `EXACT_UP_TO`,
    pgmpy's `HillClimbSearch` from the current structure."""
    order = {n: i for i, n in enumerate(names)}
    if len(names) > EXACT_UP_TO:
        from pgmpy.base import DAG
        from pgmpy.causal_discovery import HillClimbSearch

        score, frame = _expected_bic(names, patterns, weights)
        dag = DAG()
        dag.add_nodes_from(names)
        dag.add_edges_from(sorted(start.edges))
        search = HillClimbSearch(scoring_method=score, start_dag=dag, return_type="dag", show_progress=False)
        graph = search.fit(frame).causal_graph_
        return {n: tuple(sorted(graph.predecessors(n), key=order.__getitem__)) for n in names}
    cache: dict[tuple[str, tuple[str, ...]], float] = {}

    def score(n: str, sub: tuple[str, ...]) -> float:
        if (n, sub) not in cache:
            cache[(n, sub)] = local_bic(patterns, weights, order[n], [order[u] for u in sub])
        return cache[(n, sub)]

    best_total, best = -np.inf, {}
    for perm in itertools.permutations(names):
        total, parents = 0.0, {}
        for i, n in enumerate(perm):
            candidates = sorted(perm[:i], key=order.__getitem__)
            subsets = (tuple(c) for r in range(len(candidates) + 1)
                       for c in itertools.combinations(candidates, r))
            local, pa = max(((score(n, sub), sub) for sub in subsets),
                            key=lambda t: (t[0], -len(t[1])))
            total += local
            parents[n] = pa
        if total > best_total + 1e-9:
            best_total, best = total, parents
    return {n: best[n] for n in names}


def _parameters(names: Sequence[str], parents: Mapping[str, tuple[str, ...]], patterns: np.ndarray,
                weights: np.ndarray) -> dict[str, np.ndarray]:
    """M-step 2: the K2 posterior means (n_T + 1) / (n + 2) from the expected counts, per event
    combination of the parents — what pgmpy's `DiscreteBayesianEstimator(prior_type="K2")` gives
    on the weighted assignments (`pgmpy_parameters`; a test holds them equal). Closed form here:
    pgmpy's estimator took 75 ms per EM iteration on 16 weighted rows, 80 % of a learning
    (measured with an experiment running beside it)."""
    col = {n: i for i, n in enumerate(names)}
    out = {}
    for n in names:
        pa = [col[u] for u in parents[n]]
        counts = np.zeros((2, 2 ** len(pa)))
        np.add.at(counts, (patterns[:, col[n]], combination_index(patterns[:, pa])), weights)
        out[n] = (counts[1] + 1.0) / (counts.sum(axis=0) + 2.0)
    return out


def pgmpy_parameters(names: Sequence[str], parents: Mapping[str, tuple[str, ...]], patterns: np.ndarray,
                     weights: np.ndarray) -> dict[str, np.ndarray]:
    """The same M-step by pgmpy's `DiscreteBayesianEstimator` (K2 prior, weighted rows)."""
    import pandas as pd
    from pgmpy.models import DiscreteBayesianNetwork
    from pgmpy.parameter_estimator import DiscreteBayesianEstimator

    model = DiscreteBayesianNetwork([(u, v) for v in names for u in parents[v]])
    model.add_nodes_from(names)
    keep = weights > 1e-12
    frame = pd.DataFrame(patterns[keep], columns=list(names))
    est = DiscreteBayesianEstimator(prior_type="K2", state_names={n: [0, 1] for n in names})
    cpds = {c.variables[0]: c for c in est.fit(model, frame, sample_weight=weights[keep]).parameters_}
    out = {}
    for n in names:
        cpd = cpds[n]
        evidence = list(cpd.variables[1:])
        row = cpd.get_values()[list(cpd.state_names[n]).index(1)]  # columns in product order of evidence
        if evidence != list(parents[n]):
            pos = [evidence.index(u) for u in parents[n]]
            row = row[np.argsort(combination_index(all_assignments(len(evidence))[:, pos]))]
        out[n] = np.asarray(row, dtype=float)
    return out


def unconnected(names: Sequence[str], rows: np.ndarray) -> AffordanceNetwork:
    """The network without edges, with the K2 marginals of the known values (EM's start)."""
    rows = np.asarray(rows, dtype=float)
    known = ~np.isnan(rows)
    p = ((rows == 1) & known).sum(axis=0) + 1.0
    p = p / (known.sum(axis=0) + 2.0)
    return AffordanceNetwork(tuple(names), {n: () for n in names},
                             {n: np.array([p[i]]) for i, n in enumerate(names)})


def observed_bic(network: AffordanceNetwork, rows: np.ndarray) -> float:
    """BIC of the known values: sum over rows of log P(row's known values) (the unknown ones
    summed out), minus (log N / 2) times the number of parameters."""
    rows = np.asarray(rows, dtype=float)
    patterns = all_assignments(rows.shape[1])
    consistent = ((rows[:, None, :] == patterns[None]) | np.isnan(rows)[:, None, :]).all(axis=2)
    lj = network.log_joint(patterns)
    top = lj.max()
    ll = np.log((consistent * np.exp(lj - top)[None, :]).sum(axis=1)) + top
    n_params = sum(len(network.p_true[n]) for n in network.names)
    return float(ll.sum() - 0.5 * np.log(max(len(rows), 1)) * n_params)


def _em(names: tuple[str, ...], rows: np.ndarray, net: AffordanceNetwork, max_iter: int,
        tol: float) -> tuple[AffordanceNetwork, int]:
    """EM from `net` until converged; without convergence in `max_iter` rounds (EM may alternate
    between structures) the round with the best `observed_bic`."""
    patterns = all_assignments(len(names))
    best, best_score = net, -np.inf
    for it in range(1, max_iter + 1):
        weights = expected_counts(net, rows)
        parents = _structure(names, patterns, weights, net)
        new = AffordanceNetwork(names, parents, _parameters(names, parents, patterns, weights))
        converged = new.edges == net.edges and all(
            np.max(np.abs(new.p_true[n] - net.p_true[n])) <= tol for n in names)
        net = new
        if converged:
            return net, it
        score = observed_bic(net, rows)
        if score > best_score:
            best, best_score = net, score
    return best, max_iter


def learn_network(names: Sequence[str], rows: np.ndarray, max_iter: int = 20,
                  tol: float = 1e-4) -> tuple[AffordanceNetwork, int]:
    """The affordance network of one robot's rows (Eq. 9.5) by structural EM (module docstring).

    Returns the network and the number of EM iterations made (both starts)."""
    names = tuple(names)
    rows = np.asarray(rows, dtype=float).reshape(-1, len(names))
    bad = ~np.isnan(rows) & (rows != 0) & (rows != 1)
    if bad.any():
        raise ValueError(f"affordance rows hold only 1 (T), 0 (F) or nan (⊥), got {rows[bad][0]}")
    start = unconnected(names, rows)
    if len(rows) == 0:
        return start, 0
    best, iterations = _em(names, rows, start, max_iter, tol)
    complete = rows[~np.isnan(rows).any(axis=1)]
    if len(complete) and len(complete) < len(rows):
        # second start: the structure of the complete rows (module docstring)
        w = expected_counts(start, complete)
        patterns = all_assignments(len(names))
        parents = _structure(names, patterns, w, start)
        second = AffordanceNetwork(names, parents, _parameters(names, parents, patterns, w))
        other, it = _em(names, rows, second, max_iter, tol)
        iterations += it
        if observed_bic(other, rows) > observed_bic(best, rows) + 1e-9:
            best = other
    return best, iterations
