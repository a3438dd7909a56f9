"""Simplification heuristic, Eq. 5.29-5.31: chain and sibling merges of regions that the greedy
policy leads deterministically (P >= 0.8, §7.2) to the same place (§5.5.4)."""

from __future__ import annotations

import numpy as np

from swarm.strategy import StrategyConfig
from swarm.strategy.heuristics import Merge, greedy_action, make_heuristics
from swarm.strategy.model import RegionModel
from swarm.strategy.simplification_heuristic import SimplificationHeuristic, succ

# deterministic_p = 0.8, min_split_visits = 10; the paths below rely on a tried action beating
# an untried one, so untried actions stay at initial_q (not valued by what they did elsewhere)
CFG = StrategyConfig(heuristics=(), untried_q="initial")

A, B, C, D = 0.0, 10.0, 20.0, 30.0  # where the regions lie on a line


def _model(paths: list[list[tuple[float, int]]], n_actions: int = 2,
           fail_at: tuple[float, ...] = ()) -> tuple[RegionModel, dict[float, int]]:
    """Episodes along `paths` [(x, action to the next x), ..., (x_last, -1)], reward rate
    1 + action per move (so a tried action beats an untried one, and action 1 beats action 0);
    then one region per place A..D."""
    model = RegionModel(1, n_actions, CFG)
    for k, path in enumerate(paths):
        jitter = 0.01 * (k % 7)
        model.start(np.array([path[0][0] + jitter]))
        for (_, a), (x2, _) in zip(path[:-1], path[1:]):
            model.record(a, 1.0, 0.0, 1.0 + a, x2 in fail_at,
                         np.array([x2 + jitter]))
    ids = model.abstraction.members(0)
    x = model.experience.observations(ids)[:, 0].round()
    places = sorted(set(x.tolist()))
    new = model.split(0, [ids[x == p] for p in places])
    model.sweeping.touch_all()
    while model.sweeping.pending:
        model.sweep()
    return model, dict(zip(places, new))


def _h(**kw) -> SimplificationHeuristic:
    return SimplificationHeuristic(CFG, **{"min_age": 0, **kw})


def test_succ_is_defined_only_for_nearly_deterministic_actions():
    model, r = _model([[(A, 0), (B, -1)]] * 8 + [[(A, 0), (C, -1)]] * 2)  # P = 0.8
    assert succ(model, r[A], 0, 0.8) == r[B]
    assert succ(model, r[A], 0, 0.81) is None
    assert succ(model, r[A], 0, 0.8, min_n=11) is None  # 10 tries only
    assert succ(model, r[A], 1, 0.8) is None  # never tried


def test_chain_merge_fires_for_a_deterministic_chain_with_one_action():
    model, r = _model([[(A, 0), (B, 0), (C, -1)]] * 12)
    assert greedy_action(model, r[A]) == greedy_action(model, r[B]) == 0
    proposal = _h().propose(model, r[A], None)
    assert isinstance(proposal, Merge) and set(proposal.regions) == {r[A], r[B]}
    assert "chain" in proposal.reason
    new = model.merge(proposal.regions)
    assert model.abstraction.size(new) == 24
    assert _h().propose(model, new, None) is None  # A+B -> A+B or C: not deterministic any more


def test_chain_merge_stays_quiet_when_not_deterministic_or_actions_differ():
    noisy = [[(A, 0), (B, 0), (C, -1)]] * 7 + [[(A, 0), (D, -1)]] * 3  # P(B|A, 0) = 0.7
    model, r = _model(noisy)
    assert _h().propose(model, r[A], None) is None
    model, r = _model([[(A, 0), (B, 0), (C, -1)]] * 8 + [[(A, 0), (B, 0), (D, -1)]] * 3)
    assert _h().propose(model, r[A], None) is None  # P(C|B, 0) = 0.73
    model, r = _model([[(A, 0), (B, 1), (C, -1)]] * 12)  # pi(A) = 0 != pi(B) = 1
    assert greedy_action(model, r[B]) == 1
    assert _h().propose(model, r[A], None) is None
    # B -> C is deterministic with action 0 too, but pi(B) = 1: Eq. 5.30 needs pi(s'') = pi(s')
    model, r = _model([[(A, 0), (B, 0), (C, -1)]] * 12 + [[(B, 1), (C, -1)]] * 12)
    assert greedy_action(model, r[B]) == 1 and succ(model, r[B], 0, 0.8, 10) == r[C]
    assert _h().propose(model, r[A], None) is None


def test_sibling_merge_fires_for_two_regions_leading_to_the_same_one():
    model, r = _model([[(A, 0), (C, -1)]] * 11 + [[(B, 0), (C, -1)]] * 11)
    proposal = _h().propose(model, r[A], None)
    assert isinstance(proposal, Merge) and set(proposal.regions) == {r[A], r[B]}
    assert "sibling" in proposal.reason
    assert set(_h().propose(model, r[B], None).regions) == {r[A], r[B]}


def test_sibling_merge_stays_quiet_when_not_deterministic_or_actions_differ():
    model, r = _model([[(A, 0), (C, -1)]] * 11 + [[(B, 0), (C, -1)]] * 7 + [[(B, 0), (D, -1)]] * 4)
    assert _h().propose(model, r[A], None) is None  # P(C|B, 0) = 0.64
    model, r = _model([[(A, 0), (C, -1)]] * 11 + [[(B, 1), (C, -1)]] * 11)  # pi(B) = 1
    assert _h().propose(model, r[A], None) is None
    both = [[(A, 0), (C, -1)]] * 11 + [[(B, 0), (C, -1)]] * 11 + [[(B, 1), (C, -1)]] * 11
    model, r = _model(both)  # B -> C deterministic with action 0 as well, but pi(B) = 1
    assert greedy_action(model, r[B]) == 1 and succ(model, r[B], 0, 0.8, 10) == r[C]
    assert _h().propose(model, r[A], None) is None
    model, r = _model([[(A, 0), (C, -1)]] * 11 + [[(B, 0), (C, -1)]] * 9)  # B: 9 < 10 tries
    assert _h().propose(model, r[A], None) is None


def test_guards_against_undoing_a_split():
    paths = [[(A, 0), (B, 0), (C, -1)]] * 12
    model, r = _model(paths)
    h = SimplificationHeuristic(CFG)  # min_age = min_split_visits = 10
    assert h.propose(model, r[A], None) is None  # both regions just came out of a split
    for k in range(10):  # fresh evidence for both
        model.start(np.array([A + 0.001 * k]))
        model.record(0, 1.0, 0.0, 1.0, False, np.array([B]))
        model.record(0, 1.0, 0.0, 1.0, False, np.array([C]))
    model.sweeping.touch_all()
    while model.sweeping.pending:
        model.sweep()
    assert isinstance(h.propose(model, r[A], None), Merge)
    # the union would fail at a rate the failure heuristic splits: 12 of 24 moves of action 0
    model, r = _model(paths, fail_at=(C,))
    assert model.smdp.failure_rate(r[B], 0) == 1.0
    assert _h().propose(model, r[A], None) is None
    model, r = _model(paths, fail_at=(B, C))  # always fails: f = 1 is homogeneous, merge
    assert isinstance(_h().propose(model, r[A], None), Merge)


def test_registered():
    cfg = StrategyConfig(heuristics=("failure", "transition", "reward", "simplification"))
    assert [h.name for h in make_heuristics(cfg)] == ["failure", "transition", "reward",
                                                       "simplification"]


def test_self_loops_and_two_cycles_do_not_merge():
    model, r = _model([[(A, 0), (B, 0), (A, -1)]] * 12)  # A -> B -> A: s would be s'
    assert succ(model, r[A], 0, 0.8, 10) == r[B] and succ(model, r[B], 0, 0.8, 10) == r[A]
    assert _h().propose(model, r[A], None) is None
    stay = [[(A, 0)] * 12 + [(A, -1)]] + [[(B, 0), (A, -1)]] * 11  # A stays in A (a wall)
    model, r = _model(stay)
    assert succ(model, r[A], 0, 0.8, 10) == r[A] and succ(model, r[B], 0, 0.8, 10) == r[A]
    assert _h().propose(model, r[A], None) is None and _h().propose(model, r[B], None) is None
