"""Split groups cut into connected parts (swarm/strategy/connected.py)."""

from __future__ import annotations

import numpy as np

from swarm.strategy import Strategy, StrategyConfig
from swarm.strategy.connected import connected_parts, split_groups
from swarm.strategy.heuristics import Split


def test_far_patches_are_separate_parts_and_a_cloud_stays_whole():
    rng = np.random.default_rng(0)
    near = rng.normal(0.0, 0.05, (30, 2))
    far = rng.normal(5.0, 0.05, (20, 2))
    labels = connected_parts(np.r_[near, far], gap=1.5, extent=0.25)
    assert len(set(labels[:30])) == 1 and len(set(labels[30:])) == 1 and labels[0] != labels[30]
    cloud = rng.uniform(0.0, 1.0, (500, 4))  # a continuous cloud: spacings vary, no wide gap
    assert set(connected_parts(cloud, gap=1.5, extent=0.25)) == {0}
    assert set(connected_parts(np.r_[near, far], gap=0.0)) == {0}  # turned off
    # a stray point is no part of its own with min_part 2: it joins the nearest larger part
    stray = np.r_[near, far, [[2.0, 2.0]]]
    assert len(set(connected_parts(stray, gap=1.5, extent=0.25))) == 3
    labels = connected_parts(stray, gap=1.5, extent=0.25, min_part=2)
    assert len(set(labels)) == 2 and labels[-1] == labels[0]
    # duplicates count once for the spacing: a grid of cells visited many times
    cells = np.array([(x, 0) for x in (0, 1, 2, 7, 8)] * 5, dtype=float)
    parts = connected_parts(cells, gap=1.5)
    assert len(set(parts[cells[:, 0] < 3])) == 1 and parts[0] != parts[3]


def test_split_groups_keeps_order_and_ids():
    obs = {1: (0.0, 0.0), 2: (0.1, 0.0), 3: (9.0, 0.0), 4: (9.1, 0.0), 5: (0.2, 0.0), 6: (4.0, 4.0)}
    groups = (np.array([1, 3, 2, 4, 5]), np.array([6]))
    out = split_groups(groups, lambda ids: np.array([obs[int(i)] for i in ids]), 1.5)
    assert [g.tolist() for g in out] == [[1, 2, 5], [3, 4], [6]]


def test_a_split_of_two_patches_makes_a_region_per_patch():
    """The strategy applies the cut to every split: a failure-style group holding observations
    at two distant walls becomes two regions, the other group a third."""
    strategy = Strategy(2, 2, StrategyConfig(heuristics=()))
    rng = np.random.default_rng(1)
    points = np.r_[rng.uniform(-0.2, 0.2, (30, 2)), rng.uniform(-0.2, 0.2, (30, 2)) + (5, 0),
                   rng.uniform(-0.2, 0.2, (30, 2)) + (2.5, 3)]
    strategy.observe(points[0])
    for p in points[1:]:
        strategy.observe(p, (0.0, -1.0), 1.0, False, 0, rng)
    ids = strategy.model.experience.ids()
    both_walls, middle = ids[:60], ids[60:]
    strategy._apply(Split(0, (both_walls, middle), "test"))
    assert strategy.n_regions == 3
    regions = {strategy.region(np.array(p)) for p in ((0, 0), (5, 0), (2.5, 3))}
    assert len(regions) == 3
