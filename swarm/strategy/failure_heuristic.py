"""Failure heuristic (§5.5.2, Eq. 5.27): split a region whose greedy action fails sometimes.

The failure rate f of a region is that of its greedy action a = pi(s): failed traces / all
traces of a in s. A rate strictly between theta_f and 1 - theta_f means the region mixes states
where a works with states where it does not, so the region is split in two: the observations
where a failed form one new region and those where it succeeded the other; the observations of
the region's other actions go to the nearer of the two (Eq. 5.22). Each new region then gets its
own greedy action.

Choices: the rate is only trusted after `min_split_visits` traces of the greedy action (the
thesis gives no minimum; with theta_f = 0.01 a single early failure would split), and no split
happens once `max_regions` regions exist.

Beyond the thesis (`strategy.split_actions`): with "executed" (the default) the strategy also asks
`for_action` about the action just executed when it is not the greedy one. The thesis looks at
pi(s) alone; but in a region that mixes holding an object and not, pi(s) = "approach the black
base" failed 12 of 14 times empty-handed (its base out of sight), so P_f (Fig. 5.4) chose it in
only 21 % of the decisions and never once while holding in 1,500 s (ch8 alone, seed 2, robot r4):
its traces cannot show the distinction. "Approach an object" shows it exactly (it fails at once
when the gripper is full, and mostly succeeds when not), and is never looked at. Any split still
has to pass `supported_groups`. "greedy" is the thesis' reading.
"""

from __future__ import annotations

import numpy as np

from swarm.strategy.config import StrategyConfig
from swarm.strategy.heuristics import Proposal, Split, splittable_action
from swarm.strategy.model import RegionModel


class FailureHeuristic:
    """Eq. 5.27: split s when theta_f < f(s, pi(s)) < 1 - theta_f."""

    name = "failure"

    def __init__(self, config: StrategyConfig) -> None:
        self.theta_f = config.theta_f
        self.min_visits = config.min_split_visits
        self.max_regions = config.max_regions

    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """Split `region` into failed and succeeded traces of its greedy action, or None."""
        a = splittable_action(model, region, self.min_visits, self.max_regions)
        if a is None:
            return None
        return self.for_action(model, region, a)

    def for_action(self, model: RegionModel, region: int, a: int) -> Proposal | None:
        """Split `region` into failed and succeeded traces of action `a`, or None."""
        if (model.abstraction.n_regions >= self.max_regions
                or model.smdp.n_sa(region, a) < self.min_visits):
            return None
        f = model.smdp.failure_rate(region, a)
        if not self.theta_f < f < 1.0 - self.theta_f:
            return None
        ids = model.traces(region, a)
        failed = model.experience.outcomes(ids)[3]
        return Split(region, (ids[failed], ids[~failed]), f"failure rate {f:.3f} of action {a}")
