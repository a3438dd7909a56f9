"""Failure heuristic, Eq. 5.27: split where the greedy action fails only sometimes (§5.5.2)."""

from __future__ import annotations

import numpy as np

from swarm.strategy import Strategy
from swarm.strategy.config import StrategyConfig
from swarm.strategy.failure_heuristic import FailureHeuristic
from swarm.strategy.heuristics import Split
from swarm.strategy.model import RegionModel


def _wall_model(n: int = 30, wall: float = 7.0) -> RegionModel:
    """1-D corridor, one action (east); it fails beyond x = wall."""
    cfg = StrategyConfig(heuristics=())
    model = RegionModel(1, 1, cfg)
    xs = np.linspace(0.0, 10.0, n)
    model.start(np.array([xs[0]]))
    for x in xs[1:]:
        model.record(0, 1.0, 0.0, -1.0, bool(x > wall), np.array([x]))
    return model


def test_mixed_failure_rate_splits_into_failed_and_succeeded_traces():
    model = _wall_model()
    h = FailureHeuristic(StrategyConfig())
    proposal = h.propose(model, 0, None)
    assert isinstance(proposal, Split) and proposal.region == 0
    failed, ok = proposal.groups
    fails = model.experience.outcomes(failed)[3]
    assert fails.all() and not model.experience.outcomes(ok)[3].any()
    assert len(failed) + len(ok) == model.smdp.n_sa(0, 0)
    new = model.split(0, proposal.groups)
    rates = sorted(model.smdp.failure_rate(r, 0) for r in new)
    assert rates == [0.0, 1.0]  # both new regions are homogeneous
    assert h.propose(model, new[0], None) is None and h.propose(model, new[1], None) is None


def test_homogeneous_or_rare_evidence_does_not_split():
    h = FailureHeuristic(StrategyConfig())
    assert h.propose(_wall_model(wall=100.0), 0, None) is None  # never fails: f = 0
    assert h.propose(_wall_model(n=8, wall=5.0), 0, None) is None  # 7 traces < min_split_visits
    strict = FailureHeuristic(StrategyConfig(theta_f=0.4))
    assert strict.propose(_wall_model(wall=8.5), 0, None) is None  # f = 0.17 < theta_f = 0.4
    assert h.propose(_wall_model(wall=8.5), 0, None) is not None  # ... but > 0.01


def _mixed_region(split_actions: str) -> Strategy:
    """One region that mixes holding (o[0] = 0) and not: action 1 (the greedy one, well paid)
    is only ever tried empty-handed, action 0 ("fetch") fails exactly when holding."""
    rng = np.random.default_rng(5)
    st = Strategy(2, 2, StrategyConfig(split_actions=split_actions, heuristics=("failure",)))
    o = np.array([1.0, 0.5])
    st.observe(o)
    for i in range(60):
        holding = i % 2 == 1
        nxt = np.array([0.0 if holding else 1.0 + rng.uniform(0, 1), rng.uniform(0, 1)])
        if holding:  # fetch while the gripper is full: fails at once
            st.observe(nxt, (0.0, 0.0), 0.1, True, action=0, rng=rng)
        elif i % 4 == 0:
            st.observe(nxt, (5.0, 0.0), 1.0, False, action=1, rng=rng)
        else:
            st.observe(nxt, (0.0, 0.0), 3.0, False, action=0, rng=rng)
    return st


def test_the_executed_actions_failures_split_what_the_greedy_action_never_sees():
    """split_actions = "executed": the failure heuristic also looks at the action just
    executed, whose failures tell holding from not; the thesis' reading ("greedy") cannot."""
    executed, greedy = _mixed_region("executed"), _mixed_region("greedy")
    assert greedy.n_regions == 1
    assert executed.n_regions >= 2
    assert executed.region(np.array([0.0, 0.5])) != executed.region(np.array([1.5, 0.5]))
