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
    strategy = Strategy(2, 2, StrategyConfig(heuristics=(), split_evidence="proposal"))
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


def test_the_region_s_other_actions_support_a_cut_their_own_traces_are_too_few_for():
    """Twelve traces of the proposing action cannot show the holding cut at 1e-3; the region's
    other actions, whose outcomes also turn on holding, can (`split_evidence = "region"`)."""
    from swarm.strategy.connected import outcome_classes, region_evidence, supported_groups

    rng = np.random.default_rng(4)
    n = 80
    holding = np.arange(n) % 2 == 0
    obs = np.stack([np.where(holding, 0.0, rng.uniform(0.3, 3.0, n)), rng.uniform(0.5, 3.0, n)], 1)
    of = lambda ids: obs[ids]  # noqa: E731
    actions = rng.integers(0, 4, n)
    # fetch (0) fails when holding; the carries (1-3) pay when holding, not otherwise
    failed = np.where(actions == 0, holding, rng.random(n) < 0.1)
    reward = np.where((actions > 0) & holding & ~failed, 20.0, 0.0)
    outcomes = outcome_classes(failed, reward)
    ids = np.arange(n)
    few = ids[actions == 3][:12]  # the proposal: 12 traces of action 3, failed against succeeded
    f3 = failed[few] | (reward[few] == 0)
    proposal = (few[f3], few[~f3])
    assert len(supported_groups(proposal, of, 2, 5)) == 1  # its own traces: too few
    groups = supported_groups(proposal, of, 2, 5, region=(ids, actions, outcomes))
    assert len(groups) == 2
    # a cut that the outcomes do not turn on is not supported by them either
    side = rng.random(n) < 0.5
    assert region_evidence(side, actions, outcomes) > 0.01
    assert region_evidence(holding, actions, outcomes) < 1e-6
    assert region_evidence(np.zeros(n, bool), actions, outcomes) == 1.0
