"""Parameters of the strategy layer (§5, defaults from §7.2) in one frozen dataclass.

Every field is declared with `swarm.params.param` (bounds, choices), so a `[robots.strategy]`
table and a `StrategyConfig` built in code are checked by the same code (`swarm.params`). Where
§7.2 gives a value it is the default; everything else is our choice and says so.
"""

from __future__ import annotations

from dataclasses import dataclass

from swarm.errors import SwarmError
from swarm.params import Invalid, Params, param

HEURISTIC_NAMES = ("failure", "transition", "reward", "simplification")


class StrategyError(SwarmError):
    """A strategy was used against its contract (e.g. an action outside the action set) or a
    checkpoint cannot be restored (wrong format or version)."""


_p = param


@dataclass(frozen=True)
class StrategyConfig(Params, key="strategy"):
    """The strategy layer of one motivation (§5); defaults from §7.2 where the thesis has one."""

    beta: float = _p(0.1, lo=1e-9, hi=100.0)
    """Continuous discount beta of the SMDP, reward after t seconds weighs e^{-beta t} (§5.1.2, §7.2)."""
    reward_estimate: str = _p("sample", choices=("sample", "factored"))
    """R-hat(s, a) of Eq. 5.15: the mean of the transitions' own discounted rewards ("sample",
    the expectation of Eq. 5.14 without assuming duration and reward independent), or Eq. 5.20's
    mean discount times mean reward ("factored", as printed). See smdp.py."""
    horizon: int | None = _p(None, lo=2, integer=True, optional=True)
    """Experience horizon theta_M in interactions, None = unbounded (§5.5.5, §7.2; §8.6.1: 2,000)."""
    observation_scale: tuple[float, ...] | None = _p(None, lo=1e-12, optional=True)
    """Per-dimension unit of I_s: dimension i is divided by scale[i] before distances (None = all 1)."""
    initial_q: float = _p(0.0)
    """Q of an (s, a) never tried and V of a region with no experience; 0 = "nothing expected" (ours)."""
    untried_q: str = _p("elsewhere", choices=("initial", "elsewhere"))
    """Q of an action never tried in a region: "initial" = initial_q (the neutral reading),
    "elsewhere" = its highest Q in a region where it was tried (ours; sweeping.py). Measured
    against it on ctf1 (ch7_round_rear, learned_evidence_held, seed 13, 109 s a push): a small
    free region at the base (7 rows) took V 121.5 from the prior of an action it had not tried,
    the Q that action has where the robot holds an object; a chance of 1-2 % a second of
    dithering into it outvalued a sure 25-s approach to the object (e^(-0.1 x 25) = 0.08), and
    the robot turned on the spot at the base 40 times a push. With "initial" that seed takes 34 s."""
    max_backups: int = _p(20, lo=1, integer=True)
    """Bellman backups of prioritized sweeping per strategy step (ours; Moore & Atkeson use a few)."""
    sweep_tolerance: float = _p(1e-6, lo=0.0)
    """A region enters the sweeping queue only if its priority (Bellman error) exceeds this (ours)."""
    tie_tolerance: float = _p(1e-4, lo=0.0)
    """Q values within this of the best count as ties of Eq. 5.16; act() breaks ties at random (ours)."""
    epsilon: float = _p(0.1, lo=0.0, hi=0.5)
    """epsilon of P_f (Fig. 5.4): random-action probability when the greedy action never fails (ours)."""
    epsilon_visits: float | None = _p(500.0, lo=1e-9, optional=True)
    """GLIE decay: epsilon(s) = epsilon * c / (c + n(s)) after n(s) transitions from s; None = constant."""
    heuristics: tuple[str, ...] = _p(HEURISTIC_NAMES, choices=HEURISTIC_NAMES)
    """Abstraction heuristics in the order they are tried after each interaction (§5.5)."""
    theta_tv: float = _p(0.2, lo=0.0)
    """Transition heuristic: split when QVar > theta_TV, Eq. 5.26 (§7.2: 0.2)."""
    theta_f: float = _p(0.01, lo=1e-9, hi=0.5)
    """Failure heuristic: split when theta_f < f < 1 - theta_f, Eq. 5.27 (§7.2: 0.01)."""
    reward_window: int = _p(20, lo=2, integer=True)
    """Reward heuristic: window n of the last reward rates of a region, Eq. 5.28 (§7.2: 20)."""
    theta_rv: float = _p(0.01, lo=0.0)
    """Reward heuristic: minimum reward-rate variance theta_RV, Eq. 5.28 (§7.2: 0.01)."""
    theta_l: int = _p(6, lo=1, integer=True)
    """Reward heuristic: minimum length theta_l of both sub-sequences, Eq. 5.28 (§7.2: 6)."""
    deterministic_p: float = _p(0.8, lo=0.5, hi=1.0)
    """Simplification heuristic: a is deterministic in s if P(s'|s, a) >= this, Eq. 5.29 (§7.2: 0.8)."""
    min_split_visits: int = _p(10, lo=1, integer=True)
    """A heuristic splits a region only after this many transitions of its greedy action (ours)."""
    max_regions: int = _p(1000, lo=1, integer=True)
    """No split once this many regions exist (ours: a bound on memory and sweeping cost)."""
    split_clusters: int = _p(2, lo=2, hi=16, integer=True)
    """Transition heuristic: clusters of greedy traces by Q(s, a, s'), hence new regions, per split (ours)."""
    split_gap: float = _p(1.5, lo=0.0)
    """Every split group l_i is cut into its connected parts: observations closer than this many
    times the median nearest-neighbour spacing of the group are connected (ours; 0 turns it off).
    See swarm/strategy/connected.py."""
    split_extent: float = _p(0.25, lo=0.0, hi=1.0)
    """... and the cut is at least this fraction of the group's extent (the diagonal of its
    bounding box), so that only wide gaps cut a continuous cloud (ours)."""
    split_min_part: int = _p(2, lo=1, integer=True)
    """... and a part of fewer observations joins its nearest larger part (ours: an outlier of a
    continuous cloud is no region of its own)."""
    split_depth: int = _p(2, lo=0, hi=8, integer=True)
    """Before a split, its groups are re-drawn as far as the observations can tell them apart:
    a decision tree of this depth (leaves of at least `min_split_visits` observations) predicts
    each grouped observation's group from the observation, and a split left with fewer than two
    groups is not made (swarm/strategy/connected.py `supported_groups`). The thesis clusters by
    outcome alone (§5.5.1-5.5.2; 0 turns this off). Ours, because a stochastic outcome (a skill
    that fails 30 % of the time anywhere) otherwise splits a region into random halves again and
    again, and an outcome cluster mixes states that must be told apart (a failed carry and an
    empty-handed drive): tests/strategy/test_carry.py."""
    split_alpha: float = _p(1e-3, lo=0.0, hi=1.0)
    """... and the cut must be supported at this significance (chi-square tests; ours)."""
    split_evidence: str = _p("region", choices=("region", "proposal"))
    """What supports a cut the tree drew: the proposal's own groups against the cut, or else
    every interaction of the region, each action's outcomes (failed; succeeded with a reward;
    succeeded without) on the two sides, the tables' chi-square statistics summed ("region",
    ours), or the proposal's groups alone ("proposal", the earlier reading). See connected.py
    `supported_groups`."""
    split_actions: str = _p("executed", choices=("executed", "greedy"))
    """Failure heuristic (Eq. 5.27) on pi(s) and also on the action just executed ("executed",
    ours), or on pi(s) alone ("greedy", the thesis); see failure_heuristic.py."""
    transition_q: str = _p("trace", choices=("trace", "successor"))
    """Transition heuristic, Eq. 5.24-5.25: the spread of Q(s, a, s') over the greedy traces,
    each with its own duration and reward ("trace", the default: §5.5.1's wording, "the values
    for Q(s, a, s') calculated for all the greedy traces"), or over the successor regions with
    Eq. 5.23's mean statistics ("successor": Eq. 5.25 as printed). The printed form is blind to
    traces that differ in reward but end in the same region (a carry paying 10,000 and an
    empty-handed drive to the same base), and to everything while there is one region. With the
    final split settings both forms pass the L-mazes of Fig. 5.5 (trace: 7 of 8 seeds in both
    sizes); in an earlier setting the trace form did a little worse on the 10 x 8 maze (16 vs 18
    of 24 seeds)."""
    kmeans_n_init: int = _p(3, lo=1, integer=True)
    """Transition heuristic: KMeans restarts (n_init), seeded from the generator passed in (ours)."""
    tree_buffer: int = _p(64, lo=1, integer=True)
    """Abstraction: recent insertions searched by brute force beside the kd-tree, at least (ours)."""
    tree_dead_fraction: float = _p(0.25, lo=0.0, hi=1.0)
    """Abstraction: rebuild the kd-tree once this fraction of its points has been deleted (ours)."""
    sample_triggers: bool = _p(True)
    """§5.6 at the end of a skill: a new action only once the observation moved more than
    theta_o, a transition reward beyond theta_r came or theta_t passed; until then the robot
    waits (swarm/robot/learning.py). False: every skill end is a sample. Without it a skill that
    ends at once and changes nothing (fetch while holding, drive to the base it stands on) is a
    0.1-s self-loop whose Q is 0.99 V(s), as good as the region's best action: 1,190 of 1,676
    interactions of six ctf3 learners in 1,500 s were 0.1 s long, and 105 of 113 such failures
    were followed by the same action (`swarm debug`)."""
    theta_o: float = _p(0.1, lo=0.0)
    """Sample frequency: trigger when the scaled observation moved farther than this (§5.6, empirical)."""
    theta_r: float = _p(0.01, lo=0.0)
    """Sample frequency: trigger when |mu_t2 - mu_t1| exceeds this (§5.6, empirical)."""
    theta_t: float = _p(2.0, lo=0.0)
    """Sample frequency: trigger when this many seconds passed since the last trigger (§5.6, empirical)."""

    def check(self) -> None:
        if len(set(self.heuristics)) != len(self.heuristics):
            raise Invalid("heuristics", f"{list(self.heuristics)!r} names one twice")
