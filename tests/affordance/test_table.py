"""Affordance tables (Eq. 9.3, 9.5) and object clustering (§9.7.4), pure."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.affordance.cluster import cluster_objects, object_features
from swarm.affordance.table import AffordanceTable
from swarm.protocol import SeenObject

T, F, U = True, False, None


def test_tab_9_1_becomes_the_rows_of_fig_9_4():
    """Tab. 9.1: red and blue differ only in Lambda_4 on o_3."""
    t = AffordanceTable(("L1", "L2", "L3", "L4"))
    red = {1: (T, U, T, F), 2: (F, U, F, F), 3: (T, T, T, T)}
    for robot, table in (("red", red), ("blue", {**red, 3: (T, T, T, F)})):
        for o, values in table.items():
            for a, v in zip(("L1", "L2", "L3", "L4"), values):
                t.record(robot, o, a, v)
    ids, rows = t.rows("red")
    assert ids == [1, 2, 3]
    np.testing.assert_array_equal(rows, [[1, np.nan, 1, 0], [0, np.nan, 0, 0], [1, 1, 1, 1]])
    _, blue = t.rows("blue", objects=[3, 9])
    np.testing.assert_array_equal(blue, [[1, 1, 1, 0]])
    assert t.robots() == ["blue", "red"]
    assert t.explored("red") == 3 and t.explored("red", objects=[1]) == 1 and t.explored("nobody") == 0


def test_unknown_keeps_a_definite_result_and_a_new_result_replaces_it():
    t = AffordanceTable()
    t.record("r", 5, "pushable", True)
    t.record("r", 5, "pushable", None)
    assert t.rows("r")[1][0, 2] == 1.0
    t.record("r", 5, "pushable", False)
    assert t.rows("r")[1][0, 2] == 0.0
    t.record("r", 6, "liftable", None)
    assert t.explored("r") == 1 and t.rows("r")[0] == [5], "an object with only ⊥ has no row"
    assert t.unknown("r") == {(5, "pushable"): 1, (6, "liftable"): 1}
    back = AffordanceTable.from_dict(t.to_dict())
    np.testing.assert_array_equal(back.rows("r")[1], t.rows("r")[1])
    assert back.unknown("r") == t.unknown("r")
    with pytest.raises(ValueError, match="unknown affordance 'kickable'"):
        t.record("r", 5, "kickable", True)


def _objects(rng: np.random.Generator) -> list[SeenObject]:
    """§9.7.4: 18 objects in two groups, small light cubes and big heavy spheres."""
    small = [SeenObject(i, "cube", rng.uniform(0.04, 0.06), rng.uniform(0.17, 0.2), rng.uniform(1.0, 1.5),
                        rng.uniform(0.9, 1.0), 0, 0, 0, 0) for i in range(9)]
    big = [SeenObject(9 + i, "sphere", rng.uniform(0.2, 0.24), rng.uniform(0.2, 0.24), rng.uniform(4.0, 5.0),
                      rng.uniform(0.5, 0.6), 0, 0, 0, 0) for i in range(9)]
    return small + big


def test_two_groups_of_objects_make_two_clusters_by_the_elbow():
    for seed in range(5):
        labels = cluster_objects(object_features(_objects(np.random.default_rng(seed))))
        assert len(set(labels[:9])) == 1 and len(set(labels[9:])) == 1 and labels[0] != labels[9]


def test_objects_without_groups_stay_one_cluster():
    """Identical objects, and 40 objects spread uniformly over Tab. 9.3's ranges (8 samples)."""
    same = [SeenObject(i, "cube", 0.05, 0.18, 1.5, 0.95, 0, 0, 0, 0) for i in range(6)]
    assert set(cluster_objects(object_features(same))) == {0}
    for seed in range(8):
        rng = np.random.default_rng(seed)
        lo, hi = [0.04, 0.17, 1.0, 0.5], [0.24, 0.2, 5.0, 1.0]
        spread = [SeenObject(i, "cube", *rng.uniform(lo, hi), 0, 0, 0, 0) for i in range(40)]
        assert set(cluster_objects(object_features(spread))) == {0}
    assert list(cluster_objects(object_features(same[:2]))) == [0, 0]
