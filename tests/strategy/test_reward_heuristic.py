"""Reward heuristic, Eq. 5.28 / Alg. 1: split a region at a switch between constant and noisy
reward rates (§5.5.3), separating its observations before the switch from those after (§7.2)."""

from __future__ import annotations

import numpy as np

from swarm.strategy import Strategy, StrategyConfig
from swarm.strategy.heuristics import Split, make_heuristics
from swarm.strategy.model import RegionModel
from swarm.strategy.reward_heuristic import RewardHeuristic, find_switch

CFG = StrategyConfig(heuristics=())  # n = 20, theta_RV = 0.01, theta_l = 6


def _noise(m: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 1.0, m)  # variance ~ 1 >> theta_RV


def _model(rates: np.ndarray) -> RegionModel:
    """One region, one action; transition k at x = k earns reward rate rates[k]."""
    model = RegionModel(1, 1, CFG)
    model.start(np.array([0.0]))
    for k, rho in enumerate(rates):
        model.record(0, 1.0, 0.0, float(rho), False, np.array([k + 1.0]))
    return model


def _check_split(rates: np.ndarray, switch: int) -> None:
    model = _model(rates)
    proposal = RewardHeuristic(CFG).propose(model, 0, None)
    assert isinstance(proposal, Split) and proposal.region == 0
    before, after = proposal.groups
    members = model.abstraction.members(0)
    assert sorted(np.concatenate([before, after]).tolist()) == sorted(members.tolist())
    point = model.traces(0)[switch]  # first transition of the second variance regime
    assert before.max() < point and after.min() == point
    new = model.split(0, proposal.groups)
    h = RewardHeuristic(CFG)
    assert all(h.propose(model, r, None) is None for r in new)  # each side is homogeneous


def test_constant_then_noisy_splits_at_the_switch():
    _check_split(np.r_[np.full(10, -1.0), _noise(10)], 10)


def test_noisy_then_constant_splits_at_the_switch():
    _check_split(np.r_[_noise(9), np.full(11, 0.5)], 9)


def test_quiet_when_both_constant_both_noisy_or_a_part_too_short():
    h = RewardHeuristic(CFG)
    assert h.propose(_model(np.full(20, -1.0)), 0, None) is None  # both Var = 0
    assert h.propose(_model(np.r_[np.full(10, -1.0), np.full(10, 1.0)]), 0, None) is None  # a step
    assert h.propose(_model(_noise(20)), 0, None) is None  # both noisy
    assert h.propose(_model(np.r_[np.full(6, -1.0), _noise(14)]), 0, None) is None  # 6 = theta_l
    assert h.propose(_model(np.r_[_noise(13), np.full(6, -1.0)]), 0, None) is None
    assert h.propose(_model(np.r_[np.full(7, -1.0), _noise(13)]), 0, None) is not None  # 7 > 6
    assert h.propose(_model(np.r_[np.full(10, -1.0), _noise(9)]), 0, None) is None  # window < n


def test_only_the_last_n_rates_count():
    old_switch = np.r_[np.full(10, -1.0), _noise(10)]
    h = RewardHeuristic(CFG)
    assert h.propose(_model(np.r_[old_switch, _noise(20, seed=1)]), 0, None) is None
    assert h.propose(_model(np.r_[_noise(20, seed=1), old_switch]), 0, None) is not None


def test_near_zero_and_theta_rv_thresholds():
    quiet = np.full(10, 0.0)
    small = np.tile([-0.05, 0.05], 5)  # Var = 0.0025: not > theta_RV = 0.01 ...
    assert find_switch(np.r_[quiet, small], 0.01, 6) is None
    assert find_switch(np.r_[quiet, small], 0.001, 6) == 10  # ... but > 0.001
    wobble = np.tile([-0.02, 0.02], 5)  # Var = 0.0004 <= theta_RV / 10 = 0.001: ~ 0
    assert find_switch(np.r_[wobble, 10 * small], 0.01, 6) == 10
    assert find_switch(np.r_[wobble, 10 * small], 0.01, 6, near_zero=1e-5) is None


def test_registered_and_splits_inside_a_strategy():
    cfg = StrategyConfig(heuristics=("reward",))
    assert [h.name for h in make_heuristics(cfg)] == ["reward"]
    strategy = Strategy(1, 1, cfg)
    strategy.observe(np.array([0.0]))
    for k, rho in enumerate(np.r_[np.full(10, -1.0), _noise(10)]):
        strategy.observe(np.array([k + 1.0]), (0.0, float(rho)), 1.0, False, 0)
    assert strategy.model.splits == 1 and strategy.n_regions == 2
