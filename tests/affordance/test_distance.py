"""D_struct, D_param with extended event combinations, D_AN and the imitatee (§9.6, pure)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.affordance.distance import (
    choose_imitatee,
    compared_objects,
    d_an,
    d_clustered,
    d_param,
    d_param_node,
    d_struct,
    extended_point,
)
from swarm.affordance.network import AffordanceNetwork
from swarm.affordance.table import AffordanceTable

L = ("L1", "L2", "L3", "L4")


def _net(parents: dict[str, tuple[str, ...]], p: dict[str, list[float]], names=L) -> AffordanceNetwork:
    return AffordanceNetwork(names, {n: parents.get(n, ()) for n in names},
                             {n: np.array(p.get(n, [0.5] * 2 ** len(parents.get(n, ())))) for n in names})


def test_the_structures_of_fig_9_5_are_one_edit_apart():
    """§9.6.1: red has L3 -> L4 and L3 -> L1, blue only L3 -> L1: D_struct = 2 + 1 - 2 = 1."""
    red = _net({"L4": ("L3",), "L1": ("L3",)}, {})
    blue = _net({"L1": ("L3",)}, {})
    assert d_struct(red, blue) == d_struct(blue, red) == 1
    assert d_struct(red, red) == 0
    # direction counts: L1 -> L3 is another edge than L3 -> L1
    assert d_struct(blue, _net({"L3": ("L1",)}, {})) == 2


def test_fig_9_9_extends_a1_over_a3_to_four_equal_pairs():
    """A1 with P = 0.17 / 0.60 over A2, extended over (A2, A3): 0.17, 0.17, 0.60, 0.60."""
    net = _net({"L1": ("L2",)}, {"L1": [0.17, 0.60]})
    np.testing.assert_allclose(extended_point(net, "L1", ("L2", "L3")), [0.17, 0.17, 0.60, 0.60])
    # the added parent may also come first: (A3, A2) -> A2 is the low bit
    np.testing.assert_allclose(extended_point(net, "L1", ("L3", "L2")), [0.17, 0.60, 0.17, 0.60])
    with pytest.raises(ValueError, match="lacks its parents"):
        extended_point(net, "L1", ("L3",))


def test_d_param_and_d_an_on_networks_written_out_by_hand():
    """AN_1: L2 -> L1 (Fig. 9.6a); AN_2: L2 -> L1 <- L3 (Fig. 9.6b).
    L1: |0.17 - 0.20| + |0.17 - 0.10| + |0.60 - 0.50| + |0.60 - 0.70| = 0.30
    L2: |0.5 - 0.4| = 0.1, L3: 0, L4: |0.9 - 0.8| = 0.1 -> D_param = 0.5
    D_struct = 1 + 2 - 2 = 1 -> D_AN(0.5) = 0.75, D_AN(0.25) = 0.25 + 0.375 = 0.625."""
    a = _net({"L1": ("L2",)}, {"L1": [0.17, 0.60], "L2": [0.5], "L3": [0.3], "L4": [0.9]})
    b = _net({"L1": ("L2", "L3")}, {"L1": [0.20, 0.10, 0.50, 0.70], "L2": [0.4], "L3": [0.3], "L4": [0.8]})
    assert d_param_node(a, b, "L1") == pytest.approx(0.30)
    assert d_param(a, b) == pytest.approx(0.50)
    assert d_param(b, a) == pytest.approx(0.50)
    assert d_an(a, b, 0.5) == pytest.approx(0.75)
    assert d_an(a, b, 0.25) == pytest.approx(0.625)
    with pytest.raises(ValueError, match="eta"):
        d_an(a, b, 1.5)


def test_both_networks_lacking_the_others_edge_extend_to_the_union_fig_9_8():
    """AN_a: L2 -> L1 (0.2 / 0.8); AN_b: L3 -> L1 (0.3 / 0.6). Over (L2, L3):
    a = 0.2 0.2 0.8 0.8, b = 0.3 0.6 0.3 0.6 -> 0.1 + 0.4 + 0.5 + 0.2 = 1.2."""
    a = _net({"L1": ("L2",)}, {"L1": [0.2, 0.8]})
    b = _net({"L1": ("L3",)}, {"L1": [0.3, 0.6]})
    assert d_param_node(a, b, "L1") == pytest.approx(1.2)
    assert d_struct(a, b) == 2


def test_d_param_does_not_depend_on_the_order_of_the_names():
    a = _net({"L1": ("L2", "L3")}, {"L1": [0.1, 0.2, 0.3, 0.4]})
    b = _net({"L1": ("L3",)}, {"L1": [0.5, 0.9]})
    names = ("L4", "L3", "L2", "L1")
    b_reordered = AffordanceNetwork(names, dict(b.parents), dict(b.p_true))
    assert d_param(a, b_reordered) == pytest.approx(d_param(a, b))
    # over (L2, L3): a = .1 .2 .3 .4, b = .5 .9 .5 .9 -> .4 + .7 + .2 + .5 = 1.8
    assert d_param_node(a, b, "L1") == pytest.approx(1.8)


def test_networks_over_different_affordances_are_refused():
    with pytest.raises(ValueError, match="different affordances"):
        d_struct(_net({}, {}), _net({}, {}, names=("L1", "L2")))


def test_the_imitatee_is_the_nearest_other_robot_and_nobody_past_the_threshold():
    d = {"me": 0.0, "r2": 0.23, "r3": 3.69, "r4": float("nan")}
    assert choose_imitatee("me", d) == "r2"
    assert choose_imitatee("me", d, threshold=0.2) is None
    assert choose_imitatee("me", {"me": 0.0}) is None
    assert choose_imitatee("me", {"b": 1.0, "a": 1.0}) == "a"


def test_the_cluster_weighted_distance_of_eq_9_32():
    """Two clusters, eta = 1 (D_struct only): cluster 1 differs by one edge (D_AN = 1), cluster 2
    by two (D_AN = 2). Sizes a = (4, 2), b = (6, 1): k_1 = 4, k_2 = 1 (Eq. 9.34), k = 5 (ours,
    module docstring) -> 4/5 * 1 + 1/5 * 2 = 1.2."""
    base = _net({}, {})
    one = _net({"L1": ("L2",)}, {})
    two = _net({"L1": ("L2",), "L4": ("L3",)}, {})
    assert d_clustered([base, base], [one, two], [4, 2], [6, 1], eta=1.0) == pytest.approx(1.2)
    # a cluster one robot has no data in adds nothing; no shared data at all: undefined
    assert d_clustered([base, base], [one, two], [4, 0], [6, 1], eta=1.0) == pytest.approx(1.0)
    assert np.isnan(d_clustered([base, base], [one, two], [4, 0], [0, 1], eta=1.0))
    with pytest.raises(ValueError, match="one network and one size"):
        d_clustered([base], [base, base], [1], [1])


def test_a_pair_is_compared_on_the_objects_both_were_seen_exploring_unless_told_own():
    """a has rows of objects 0-3, b of 2-5; a ⊥ alone makes no row (b on object 9)."""
    t = AffordanceTable()
    for o in range(4):
        t.record("a", o, "pushable", True)
    for o in range(2, 6):
        t.record("b", o, "seizable", False)
    t.record("b", 9, "liftable", None)
    assert compared_objects(t, "a", "b") == ([2, 3], [2, 3])
    assert compared_objects(t, "a", "b", "own") == ([0, 1, 2, 3], [2, 3, 4, 5])
    assert compared_objects(t, "a", "b", within=[0, 1, 3, 5]) == ([3], [3])
    assert compared_objects(t, "a", "nobody") == ([], [])
    with pytest.raises(ValueError, match="objects must be one of shared, own"):
        compared_objects(t, "a", "b", "both")
