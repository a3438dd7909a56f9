"""Transition heuristic, Eq. 5.23-5.26: split where greedy traces lead to successors of very
different value (§5.5.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Split
from swarm.strategy.model import RegionModel
from swarm.strategy.transition_heuristic import TransitionHeuristic, qvar


def _fork() -> tuple[RegionModel, int, int, int]:
    """Region R = x in [0, 4): from x < 2 action 0 reaches H (x = 100, +10 on arrival, where a
    self loop pays rate 1), from x >= 2 it reaches L (x = -100, -10 on arrival)."""
    model = RegionModel(1, 1, StrategyConfig(heuristics=()))
    for x in np.linspace(0.0, 3.9, 20):
        model.start(np.array([x]))
        high = x < 2
        model.record(0, 1.0, 10.0 if high else -10.0, 0.0, False, np.array([100.0 if high else -100.0]))
    model.start(np.array([100.0]))
    for _ in range(5):
        model.record(0, 1.0, 0.0, 1.0, False, np.array([100.0]))
    ab = model.abstraction
    ids = ab.members(0)
    x = model.experience.observations(ids)[:, 0]
    r, h, low = model.split(0, [ids[np.abs(x) < 50], ids[x > 50], ids[x < -50]])
    model.sweeping.touch_all()
    while model.sweeping.pending:
        model.sweep()
    return model, r, h, low


def test_qvar_by_hand():
    model, r, h, low = _fork()
    g = math.exp(-0.1)
    vh = 1.0 / 0.1  # the self loop in H: rho / beta
    assert model.sweeping.value(h) == pytest.approx(vh, rel=1e-4)  # sweep tolerance 1e-6
    q_h, q_l = g * (10.0 + vh), g * (-10.0 + 0.0)
    qbar = 0.5 * q_h + 0.5 * q_l
    vmax = max(abs(model.sweeping.value(s)) for s in (r, h, low))
    want = (0.5 * (qbar - q_h) ** 2 + 0.5 * (qbar - q_l) ** 2) / vmax**2  # Eq. 5.25
    value, succ, q = qvar(model, r, 0)
    assert succ == sorted([h, low])
    assert value == pytest.approx(want, rel=1e-4) and value > 0.2
    assert dict(zip(succ, q))[h] == pytest.approx(q_h, rel=1e-4)


def test_split_clusters_the_traces_by_successor_value():
    model, r, h, low = _fork()
    proposal = TransitionHeuristic(StrategyConfig()).propose(model, r, np.random.default_rng(0))
    assert isinstance(proposal, Split) and proposal.region == r
    xs = sorted(sorted(model.experience.observations(g)[:, 0].tolist()) for g in proposal.groups)
    assert [max(xs[0]) < 2.0, min(xs[1]) >= 2.0] == [True, True]
    assert sum(len(g) for g in proposal.groups) == 20
    new = model.split(r, proposal.groups)
    assert all(len(model.smdp.successors(s, 0)) == 1 for s in new)


def test_no_split_below_the_threshold_or_with_one_successor():
    model, r, h, low = _fork()
    assert TransitionHeuristic(StrategyConfig(theta_tv=50.0)).propose(model, r, None) is None
    assert TransitionHeuristic(StrategyConfig()).propose(model, h, None) is None  # self loop only
