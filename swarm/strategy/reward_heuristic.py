"""Reward heuristic (§5.5.3, Eq. 5.28, Alg. 1): split a region at a switch of reward-rate variance.

The heuristic looks at the window of the last n reward rates rho received from the region (the
transition rewards r are ignored, as the thesis says) and searches a cut k that splits the window
into an older part rho_{t-n}^{t-k-1} and a newer part rho_{t-k}^t with

    |older| > theta_l  and  |newer| > theta_l  and
    ( Var(older) ~ 0 and Var(newer) > theta_RV   or   Var(older) > theta_RV and Var(newer) ~ 0 )

(Eq. 5.28). If one exists, the region is split at that point in time: all observations of the
region made before the first interaction of the newer part form one new region, all made from
then on the other (§7.2: "All experienced states that belong to the same region before that
point are separated from those that come later").

Choices where the thesis is open:
- "~ 0" is Var <= theta_RV / 10 (`NEAR_ZERO_FRACTION`): an order of magnitude below the
  threshold that counts as "high", so the two conditions can never hold for the same part.
- Var is the population variance (ddof = 0) of the part.
- The window holds the reward rates of the transitions that *start* in the region, any action,
  oldest first by experience id (the region's interactions in time order). The heuristic waits
  until the region holds a full window of n rates.
- The cut is the switch point itself: the quiet part is extended as far as it stays "~ 0" (the
  longest quiet prefix, or suffix, of the window), and Eq. 5.28 is tested at that cut. Testing
  every cut instead would accept cuts one step inside the noisy part and, worse, a plain step
  between two constant levels (cut one before the step: constant | one old value + the new
  level, whose variance exceeds theta_RV). We treat such a step as "both constant", not as a
  variance switch; Alg. 1's histogram would split it (its Var of the whole window is high), a
  deliberate departure. Every cut returned satisfies Eq. 5.28. Alg. 1's "|change| > 1"
  (only one switch) is not required beyond what Eq. 5.28 says.
- As for the other heuristics, no split once `max_regions` regions exist.
"""

from __future__ import annotations

import numpy as np

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Proposal, Split
from swarm.strategy.model import RegionModel

NEAR_ZERO_FRACTION = 0.1
"""Var ~ 0 in Eq. 5.28 means Var <= NEAR_ZERO_FRACTION * theta_RV."""


def find_switch(rates: np.ndarray, theta_rv: float, theta_l: int,
                near_zero: float | None = None) -> int | None:
    """The cut c (older = rates[:c], newer = rates[c:]) that satisfies Eq. 5.28, or None.

    The cut is the end of the longest near-zero-variance prefix (then the newer part must be
    noisy) or the start of the longest near-zero-variance suffix (then the older part must be
    noisy); the longer quiet part wins."""
    rates = np.asarray(rates, dtype=float)
    eps = NEAR_ZERO_FRACTION * theta_rv if near_zero is None else near_zero
    m = len(rates)
    if m < 2 * (theta_l + 1):
        return None
    prefix = _longest_quiet(rates, eps)
    suffix = _longest_quiet(rates[::-1], eps)
    found = []  # (length of the quiet part, cut)
    if theta_l < prefix < m - theta_l and np.var(rates[prefix:]) > theta_rv:
        found.append((prefix, prefix))
    if theta_l < suffix < m - theta_l and np.var(rates[:m - suffix]) > theta_rv:
        found.append((suffix, m - suffix))
    return max(found)[1] if found else None


def _longest_quiet(rates: np.ndarray, eps: float) -> int:
    """The largest c with Var(rates[:c]) <= eps (c = 1 always qualifies): the population
    variances of every prefix at once, from running sums of the rates shifted by the first one
    (shifting keeps the sums small, so the one-pass formula loses no precision here)."""
    x = rates - rates[0]
    c = np.arange(1, len(x) + 1)
    mean = np.cumsum(x) / c
    var = np.maximum(np.cumsum(x * x) / c - mean * mean, 0.0)
    return int(np.flatnonzero(var <= eps)[-1]) + 1


class RewardHeuristic:
    """Eq. 5.28: split s where the variance of its last n reward rates switches."""

    name = "reward"

    def __init__(self, config: StrategyConfig) -> None:
        self.n = config.reward_window
        self.theta_rv = config.theta_rv
        self.theta_l = config.theta_l
        self.max_regions = config.max_regions

    def window(self, model: RegionModel, region: int) -> tuple[np.ndarray, np.ndarray]:
        """(ids, reward rates) of the last n transitions from `region`, oldest first."""
        ids = np.sort(model.traces(region))[-self.n:]
        return ids, model.experience.outcomes(ids)[2]

    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """Split `region` into its observations before and after the variance switch, or None."""
        if model.abstraction.n_regions >= self.max_regions:
            return None
        ids, rates = self.window(model, region)
        if len(ids) < self.n:
            return None
        cut = find_switch(rates, self.theta_rv, self.theta_l)
        if cut is None:
            return None
        point = int(ids[cut])
        members = model.abstraction.members(region)
        before, after = members[members < point], members[members >= point]
        if len(before) == 0 or len(after) == 0:
            return None
        return Split(region, (before, after),
                     f"reward-rate variance switch at row {point} "
                     f"(Var {np.var(rates[:cut]):.4f} -> {np.var(rates[cut:]):.4f})")
