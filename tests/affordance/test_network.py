"""Affordance networks learned by structural EM (§9.2.1, §9.5) with unknown values (pure)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.affordance.network import (
    AffordanceNetwork,
    all_assignments,
    expected_counts,
    learn_network,
    observed_bic,
    pgmpy_parameters,
    unconnected,
)
from swarm.affordance.network import _parameters as closed_form_parameters

NAMES = ("seizable", "liftable", "pushable", "pullable")
TRUE = {("seizable", "pushable"), ("liftable", "pushable"), ("pushable", "pullable")}


def _sample(n: int, rng: np.random.Generator) -> np.ndarray:
    """A1 -> A3 <- A2, A3 -> A4: a v-structure, so the edges' directions are identifiable."""
    a1, a2 = rng.random(n) < 0.5, rng.random(n) < 0.5
    a3 = rng.random(n) < np.select([a1 & a2, a1 | a2], [0.95, 0.6], 0.05)
    a4 = rng.random(n) < np.where(a3, 0.85, 0.1)
    return np.stack([a1, a2, a3, a4], axis=1).astype(float)


@pytest.mark.parametrize("unknown, exact_at_least, skeleton_at_least",
                         [(0.0, 8, 9), (0.10, 7, 8), (0.20, 5, 9), (0.35, None, 7)])
def test_structural_em_recovers_a_known_network_with_unknown_values(unknown, exact_at_least,
                                                                    skeleton_at_least):
    """Ten samples of 200 objects. Measured (seeds 0-9): exact network 9 / 8 / 6 / 1 times and
    the right skeleton 10 / 9 / 10 / 8 times at 0 / 10 / 20 / 35 % unknown (20 seeds: module
    docstring of swarm.affordance.network). The bounds are one below what was measured."""
    exact = skeleton = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        rows = _sample(200, rng)
        rows[rng.random(rows.shape) < unknown] = np.nan
        net, _ = learn_network(NAMES, rows)
        exact += set(net.edges) == TRUE
        skeleton += {frozenset(e) for e in net.edges} == {frozenset(e) for e in TRUE}
    assert skeleton >= skeleton_at_least, (exact, skeleton)
    if exact_at_least is not None:  # at 35 % the v-structure's directions are mostly lost (1 of 10)
        assert exact >= exact_at_least, (exact, skeleton)


def test_the_parameters_follow_the_k2_estimates_of_fig_9_5():
    """Two T of three objects gives P = 0.6, "instead of 2/3" (Fig. 9.5): (2 + 1) / (3 + 2)."""
    rows = np.array([[1, 0], [0, 0], [1, 0]], dtype=float)
    net, _ = learn_network(("A1", "A2"), rows)
    assert net.edges == frozenset()
    assert net.p_true["A1"][0] == pytest.approx(0.6)
    assert net.p_true["A2"][0] == pytest.approx(0.2)


def test_an_unknown_value_is_spread_by_the_networks_posterior():
    net = unconnected(("A1", "A2"), np.array([[1, 1], [1, 0], [0, 1]], dtype=float))
    w = expected_counts(net, np.array([[1.0, np.nan], [np.nan, np.nan]]))
    assert w.sum() == pytest.approx(2.0)
    p2 = net.p_true["A2"][0]
    # row 1 splits over (1, 0) and (1, 1) by P(A2); row 2 over all four
    p1 = net.p_true["A1"][0]
    assert w[3] == pytest.approx(p2 + p1 * p2)
    assert w[2] == pytest.approx((1 - p2) + p1 * (1 - p2))


def test_a_strong_dependency_is_found_and_parameters_are_conditional():
    rng = np.random.default_rng(3)
    a = rng.random(300) < 0.5
    b = np.where(rng.random(300) < 0.9, a, ~a)
    rows = np.stack([a, b], axis=1).astype(float)
    net, it = learn_network(("A", "B"), rows)
    assert len(net.edges) == 1 and it >= 1
    child = next(v for _, v in net.edges)
    assert net.p_true[child][1] > 0.8 > 0.2 > net.p_true[child][0]
    assert observed_bic(net, rows) > observed_bic(unconnected(("A", "B"), rows), rows)


def test_bad_rows_are_named_and_a_network_round_trips():
    with pytest.raises(ValueError, match="only 1 .T., 0 .F. or nan"):
        learn_network(("A",), np.array([[2.0]]))
    net, it = learn_network(("A", "B"), np.zeros((0, 2)))
    assert it == 0 and net.edges == frozenset()
    rows = _sample(100, np.random.default_rng(1))
    net, _ = learn_network(NAMES, rows)
    back = AffordanceNetwork.from_dict(net.to_dict())
    assert back.edges == net.edges
    for n in NAMES:
        np.testing.assert_allclose(back.p_true[n], net.p_true[n])
    with pytest.raises(ValueError, match="probabilities for 1 parents"):
        AffordanceNetwork(("A", "B"), {"A": ("B",), "B": ()}, {"A": np.array([0.5]), "B": np.array([0.5])})


def test_the_closed_form_m_step_gives_what_pgmpy_estimates():
    """K2 posterior means on weighted assignments, ours against pgmpy's DiscreteBayesianEstimator."""
    rng = np.random.default_rng(5)
    patterns = all_assignments(4)
    weights = rng.uniform(0.0, 20.0, len(patterns))
    weights[3] = 0.0
    parents = {"seizable": (), "liftable": ("seizable",), "pushable": ("seizable", "liftable"),
               "pullable": ("pushable",)}
    ours = closed_form_parameters(NAMES, parents, patterns, weights)
    theirs = pgmpy_parameters(NAMES, parents, patterns, weights)
    for n in NAMES:
        np.testing.assert_allclose(ours[n], theirs[n], rtol=1e-9)


def test_beyond_the_exact_limit_pgmpys_hill_climbing_finds_a_strong_chain(monkeypatch):
    import swarm.affordance.network as network

    monkeypatch.setattr(network, "EXACT_UP_TO", 2)
    rng = np.random.default_rng(4)
    a = rng.random(300) < 0.5
    b = np.where(rng.random(300) < 0.9, a, ~a)
    c = np.where(rng.random(300) < 0.9, b, ~b)
    net, _ = learn_network(("A", "B", "C"), np.stack([a, b, c], axis=1).astype(float))
    assert {frozenset(e) for e in net.edges} == {frozenset(("A", "B")), frozenset(("B", "C"))}
    with pytest.raises(ValueError, match="not other affordances"):
        AffordanceNetwork(("A", "B"), {"A": ("X",), "B": ()},
                          {"A": np.array([0.5, 0.5]), "B": np.array([0.5])})
