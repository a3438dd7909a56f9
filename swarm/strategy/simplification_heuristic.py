"""Simplification heuristic (§5.5.4, Eq. 5.29-5.31): merge regions the greedy policy cannot tell apart.

    succ(s, a) = s'  if P(s'|s, a) ~ 1, None otherwise                              (Eq. 5.29)

with "~ 1" read as P(s'|s, a) >= deterministic_p (§7.2: 0.8). For the region s' just visited,
with a = pi(s'):
- chain merge (Eq. 5.30): s'' = succ(s', a), pi(s'') = a and succ(s'', a) = s is defined:
  s'' is superficial and is merged with s';
- sibling merge (Eq. 5.31): succ(s', a) = s and some other region s'' with pi(s'') = a has
  succ(s'', a) = s: s' and s'' expect the same future and are merged.
The proposal is a `Merge` of the two regions; `RegionModel.merge` relabels their observations,
rebuilds the statistics of the new region and of every region leading into it ("all other
regions that resulted into either s' or s'' are updated accordingly").

Choices and guards where the thesis is open:
- Evidence: succ(s, a) is only defined after `min_split_visits` transitions of a from s; one
  lucky transition is not "P ~ 1".
- Self-loops do not count: s' = s'' (an action that keeps the robot in its region, e.g. bumping
  into a wall) is not a chain, and the common target s must differ from both merged regions (a
  2-cycle s' -> s'' -> s' would merge into one absorbing region).
- Guard against undoing a split (split/merge oscillation):
  (1) age: both regions need `min_age` (default `min_split_visits`) transitions of a recorded
      after this heuristic first saw the region; a region just created by a split (or merge) is
      first seen young, so it must gather fresh evidence before it can be merged away. This is
      state of the heuristic, not of the model: after a restore every region starts young again,
      which only delays merges;
  (2) failure: no merge whose union would at once satisfy Eq. 5.27 for a (pooled failure rate
      strictly between theta_f and 1 - theta_f), i.e. a merge the failure heuristic would split.
- The chain merge is tried before the sibling merge; siblings are tried in ascending region id.
- Eq. 7.4 of §7.2 illustrates a merge of s_1, s_2 with different greedy actions; we follow
  Eq. 5.30/5.31, which require pi(s') = pi(s'').
"""

from __future__ import annotations

import numpy as np

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Merge, Proposal, greedy_action
from swarm.strategy.model import RegionModel


def succ(model: RegionModel, s: int, a: int, p_min: float, min_n: int = 1) -> int | None:
    """succ(s, a) of Eq. 5.29: the s' with P(s'|s, a) >= p_min after >= min_n tries, else None."""
    if model.smdp.n_sa(s, a) < max(1, min_n):
        return None
    for s2 in model.smdp.successors(s, a):
        if model.smdp.p(s2, s, a) >= p_min:
            return s2
    return None


class SimplificationHeuristic:
    """Eq. 5.30 (chain) and Eq. 5.31 (sibling): merge two regions with the same greedy action."""

    name = "simplification"

    def __init__(self, config: StrategyConfig, min_age: int | None = None) -> None:
        self.p_min = config.deterministic_p
        self.min_n = config.min_split_visits
        self.theta_f = config.theta_f
        self.min_age = config.min_split_visits if min_age is None else int(min_age)
        self._born: dict[int, int] = {}  # region -> experience.next_id when first seen

    # -- guards -------------------------------------------------------------------------------
    def _see(self, model: RegionModel, region: int) -> None:
        if region not in self._born:
            self._born[region] = model.experience.next_id

    def _old_enough(self, model: RegionModel, region: int, a: int) -> bool:
        if self.min_age <= 0:
            return True
        self._see(model, region)
        ids = model.traces(region, a)
        return int(np.count_nonzero(ids >= self._born[region])) >= self.min_age

    def _union_splits(self, model: RegionModel, regions: tuple[int, int], a: int) -> bool:
        n = sum(model.smdp.n_sa(r, a) for r in regions)
        f = sum(model.smdp.failure_rate(r, a) * model.smdp.n_sa(r, a) for r in regions) / n
        return self.theta_f < f < 1.0 - self.theta_f

    def _ok(self, model: RegionModel, pair: tuple[int, int], a: int) -> bool:
        young = [r for r in pair if not self._old_enough(model, r, a)]  # sees both
        return not young and not self._union_splits(model, pair, a)

    def _prune(self, model: RegionModel) -> None:
        if len(self._born) > 2 * model.abstraction.n_regions + 16:
            self._born = {r: b for r, b in self._born.items() if model.abstraction.has_region(r)}

    # -- proposal -----------------------------------------------------------------------------
    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """A chain or sibling merge of `region` (as s') with one other region, or None."""
        self._prune(model)
        self._see(model, region)
        a = greedy_action(model, region)
        target = succ(model, region, a, self.p_min, self.min_n)
        if target is None or target == region:
            return None
        # chain (Eq. 5.30): succ(s', a) = s'', pi(s'') = a, succ(s'', a) = s
        if greedy_action(model, target) == a:
            s = succ(model, target, a, self.p_min, self.min_n)
            if s is not None and s not in (region, target) and self._ok(model, (region, target), a):
                return Merge((region, target), f"chain {region} -> {target} -> {s} with action {a}")
        # sibling (Eq. 5.31): succ(s', a) = s = succ(s'', a), pi(s'') = a
        for other, b in model.smdp.predecessors(target):
            if b != a or other in (region, target) or greedy_action(model, other) != a:
                continue
            if succ(model, other, a, self.p_min, self.min_n) != target:
                continue
            if self._ok(model, (region, other), a):
                return Merge((region, other), f"siblings {region}, {other} -> {target} with action {a}")
        return None
