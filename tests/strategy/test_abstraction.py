"""State abstraction xi by nearest neighbour (§5.4, Eq. 5.21), split (Eq. 5.22) and merge (§5.5)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.strategy.abstraction import Abstraction
from swarm.strategy.config import StrategyError


class Brute:
    """The reference: a dict of points and labels searched exhaustively."""

    def __init__(self, scale):
        self.scale = np.asarray(scale, dtype=float)
        self.pts: dict[int, np.ndarray] = {}

    def nearest_d2(self, q):
        pts = np.array(list(self.pts.values())) / self.scale
        return ((pts - q / self.scale) ** 2).sum(axis=1).min()


def _assert_same_as_brute(ab: Abstraction, ref: Brute, queries: np.ndarray) -> None:
    nearest = ab.nearest_many(queries)
    labels = ab.query_many(queries)
    for q, i, lab in zip(queries, nearest, labels):
        d2 = (((ref.pts[int(i)] - q) / ref.scale) ** 2).sum()
        assert d2 == pytest.approx(ref.nearest_d2(q), abs=1e-12)
        assert lab == ab.region_of(int(i))
    assert ab.query(queries[0]) == labels[0]


def test_queries_equal_brute_force_through_inserts_deletes_splits_merges():
    rng = np.random.default_rng(7)
    scale = (1.0, 2.0, np.pi)
    ab = Abstraction(3, scale=scale, buffer_size=8, dead_fraction=0.2)
    ref = Brute(scale)
    next_id = 0
    for step in range(60):
        for _ in range(int(rng.integers(5, 40))):
            o = rng.normal(size=3) * (1, 2, 3)
            ab.insert(next_id, o)
            ref.pts[next_id] = o
            next_id += 1
        for i in rng.choice(sorted(ref.pts), size=min(len(ref.pts) - 1, int(rng.integers(0, 15))),
                            replace=False):
            ab.delete(int(i))
            del ref.pts[int(i)]
        region = ab.regions[int(rng.integers(ab.n_regions))]
        members = ab.members(region)
        if step % 3 == 0 and len(members) >= 4:
            cut = rng.permutation(members)
            ab.split(region, [cut[:2], cut[2:3]])  # the rest goes to the nearest group (Eq. 5.22)
        elif step % 3 == 1 and ab.n_regions >= 2:
            ab.merge(list(rng.choice(ab.regions, size=2, replace=False)))
        _assert_same_as_brute(ab, ref, rng.normal(size=(25, 3)) * 3)
    assert ab.rebuilds > 5  # the buffer and the tombstones were exercised
    assert sorted(ab.ids().tolist()) == sorted(ref.pts)


def test_first_observation_opens_the_first_region_and_xi_labels_by_nearest():
    ab = Abstraction(2)
    with pytest.raises(StrategyError):
        ab.query(np.zeros(2))
    assert ab.insert(0, np.zeros(2)) == 0
    assert ab.insert(1, np.array([5.0, 0.0])) == 0  # everything is one region at first (§5.5)
    a, b = ab.split(0, [np.array([0]), np.array([1])])
    assert ab.query(np.array([1.0, 0.0])) == a and ab.query(np.array([4.0, 0.0])) == b
    assert ab.insert(2, np.array([4.9, 1.0])) == b


def test_scale_decides_what_is_near():
    pts = {0: np.array([0.0, 0.0]), 1: np.array([1.0, 3.0])}
    q = np.array([0.0, 2.5])  # raw: nearer to 1; with the angle scaled by pi: nearer to 0
    for scale, want in [((1.0, 1.0), 1), ((1.0, np.pi), 0)]:
        ab = Abstraction(2, scale=scale)
        for i, p in pts.items():
            ab.insert(i, p, region=i)
        assert ab.query(q) == want


def test_split_sends_the_rest_to_the_nearest_group():
    ab = Abstraction(1)
    for i, x in enumerate([0.0, 1.0, 2.0, 8.0, 9.0, 10.0]):
        ab.insert(i, np.array([x]))
    left, right = ab.split(0, [np.array([0]), np.array([5])])
    assert ab.members(left).tolist() == [0, 1, 2] and ab.members(right).tolist() == [3, 4, 5]
    assert not ab.has_region(0) and ab.size(left) == 3
    merged = ab.merge([left, right])
    assert ab.regions == [merged] and ab.size(merged) == 6


def test_split_and_merge_reject_bad_arguments():
    ab = Abstraction(1)
    for i in range(4):
        ab.insert(i, np.array([float(i)]))
    with pytest.raises(StrategyError):
        ab.split(0, [np.array([0, 1]), np.array([1])])  # overlapping groups
    with pytest.raises(StrategyError):
        ab.split(0, [np.array([7])])  # not a member
    with pytest.raises(StrategyError):
        ab.merge([0])
    with pytest.raises(StrategyError):
        ab.insert(0, np.zeros(1))


def test_deleting_the_last_observation_removes_its_region():
    ab = Abstraction(1)
    ab.insert(0, np.array([0.0]))
    ab.insert(1, np.array([1.0]))
    a, b = ab.split(0, [np.array([0]), np.array([1])])
    assert ab.delete(1) == b
    assert ab.regions == [a] and ab.query(np.array([1.0])) == a


def test_load_restores_labels_and_queries():
    rng = np.random.default_rng(3)
    ab = Abstraction(2, buffer_size=4)
    for i in range(50):
        ab.insert(i, rng.normal(size=2))
    ab.split(0, [ab.members(0)[:10], ab.members(0)[10:]])
    ids = ab.ids()
    back = Abstraction(2)
    obs = np.array([ab._pts[ab._slot[i]] for i in ids.tolist()])
    back.load(ids, obs, ab.regions_of(ids), ab.next_region)
    q = rng.normal(size=(30, 2))
    assert back.query_many(q).tolist() == ab.query_many(q).tolist()
    assert back.regions == ab.regions and back.new_region() == ab.new_region()
