"""RegionModel keeps experience, xi, statistics and values consistent through split and merge."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.strategy.config import StrategyConfig
from swarm.strategy.model import RegionModel
from swarm.strategy.smdp import SmdpModel


def _walk(seed: int = 0, n: int = 300) -> RegionModel:
    rng = np.random.default_rng(seed)
    model = RegionModel(2, 3, StrategyConfig(heuristics=()))
    pos = rng.uniform(0, 4, 2)
    model.start(pos)
    for _ in range(n):
        a = int(rng.integers(3))
        pos = np.clip(pos + rng.normal(0, 0.5, 2), 0, 4)
        model.record(a, float(rng.uniform(0.5, 2)), float(pos[0] > 3.0) * 10, -0.1, bool(rng.random() < 0.1),
                     pos)
    return model


def _same_as_rebuild(model: RegionModel) -> None:
    fresh = SmdpModel(model.smdp.beta)
    fresh.add_many(*model.transitions(model.experience.ids()))
    assert fresh.regions() == model.smdp.regions()
    for s in fresh.regions():
        assert model.smdp.actions(s) == fresh.actions(s)
        for a in fresh.actions(s):
            assert model.smdp.successors(s, a) == fresh.successors(s, a)
            assert model.smdp.reward_hat(s, a) == pytest.approx(fresh.reward_hat(s, a), rel=1e-12)
            for s2 in fresh.successors(s, a):
                assert model.smdp.n(s, a, s2) == fresh.n(s, a, s2)
    assert set(model.sweeping.values) == set(model.abstraction.regions)


def test_split_then_merge_restores_the_statistics():
    model = _walk()
    before = {a: model.smdp.n_sa(0, a) for a in range(3)}
    ids = model.abstraction.members(0)
    x = model.experience.observations(ids)[:, 0]
    left, right = model.split(0, [ids[x < 2], ids[x >= 2]])
    _same_as_rebuild(model)
    assert model.smdp.n(left, 0, right) + model.smdp.n(left, 0, left) == model.smdp.n_sa(left, 0)
    merged = model.merge([left, right])
    _same_as_rebuild(model)
    assert {a: model.smdp.n_sa(merged, a) for a in range(3)} == before
    assert model.splits == model.merges == 1


def test_split_regions_inherit_the_value_and_get_swept():
    model = _walk(1)
    while model.sweeping.pending:
        model.sweep()
    v = model.sweeping.value(0)
    ids = model.abstraction.members(0)
    x = model.experience.observations(ids)[:, 0]
    new = model.split(0, [ids[x < 2], ids[x >= 2]])
    assert all(model.sweeping.value(r) == v for r in new) and 0 not in model.sweeping.values
    assert model.sweeping.pending >= 1
    while model.sweeping.pending:
        model.sweep()
    assert all(model.sweeping.bellman_error(r) < 1e-4 for r in new)
    assert model.sweeping.value(new[1]) > model.sweeping.value(new[0]) + 1  # nearer the reward


def test_horizon_removes_transitions_and_empty_regions():
    model = RegionModel(1, 1, StrategyConfig(heuristics=(), horizon=3))
    model.start(np.array([0.0]))
    model.record(0, 1.0, 0.0, 0.0, False, np.array([10.0]))
    a, b = model.split(0, [np.array([0]), np.array([1])])
    model.record(0, 1.0, 0.0, 0.0, False, np.array([10.0]))
    model.record(0, 1.0, 0.0, 0.0, False, np.array([10.0]))  # row 0 (region a) leaves the horizon
    assert not model.abstraction.has_region(a) and a not in model.sweeping.values
    assert model.smdp.n_transitions == 2 and model.smdp.successors(b, 0) == [b]
    _same_as_rebuild(model)
