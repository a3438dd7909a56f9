"""Where the abstraction heuristics of §5.5 plug in: the interface, the proposals, the registry.

After every interaction the strategy asks its heuristics, in the configured order, about the
region the interaction started in; the first one that proposes a change wins, and at most one
structural change happens per step (this bounds the cost of a step). A heuristic only *reads*
the `RegionModel` and returns a `Split` or a `Merge`; `Strategy` applies it, so the statistics,
values and the sweeping queue stay consistent in one place (model.py).

| name             | thesis                               | module                   | state        |
|------------------|--------------------------------------|--------------------------|--------------|
| "failure"        | §5.5.2, Eq. 5.27                     | failure_heuristic.py     | implemented  |
| "transition"     | §5.5.1, Eq. 5.23-5.26 (QVar)         | transition_heuristic.py  | implemented  |
| "reward"         | §5.5.3, Eq. 5.28, Alg. 1             | reward_heuristic.py      | implemented  |
| "simplification" | §5.5.4, Eq. 5.29-5.31 (chain/sibling)| simplification_heuristic.py | implemented |

The experience heuristic (§5.5.5) is not a proposal-maker: it is the horizon theta_M of the
experience, enforced by `RegionModel.enforce_horizon`.

To add one: write a class with `name` and `propose(model, region, rng)`, register it in
`_REGISTRY`; its name is already accepted by `StrategyConfig.heuristics`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from swarm.strategy.config import StrategyConfig, StrategyError

if TYPE_CHECKING:
    from swarm.strategy.model import RegionModel


@dataclass(frozen=True)
class Split:
    """split(s, l_1..l_n) of §5.5: each group of observation ids becomes one new region."""

    region: int
    groups: tuple[np.ndarray, ...]
    reason: str


@dataclass(frozen=True)
class Merge:
    """merge(l_1..l_n) of §5.5: these regions become one."""

    regions: tuple[int, ...]
    reason: str


Proposal = Split | Merge


class Heuristic(Protocol):
    """Proposes a change of the abstraction for one region, or None."""

    name: str

    def propose(self, model: RegionModel, region: int,
                rng: np.random.Generator | None) -> Proposal | None:
        """A split or merge for `region` (just visited), or None to leave it."""
        ...


def greedy_action(model: RegionModel, region: int) -> int:
    """pi(s) of Eq. 5.16, as the heuristics see it."""
    return model.sweeping.greedy(region)


def splittable_action(model: RegionModel, region: int, min_visits: int,
                      max_regions: int) -> int | None:
    """pi(s) when `region` may be split on its greedy traces: the region budget is not spent and
    pi(s) was tried at least `min_visits` times; None otherwise (the split heuristics' guard)."""
    if model.abstraction.n_regions >= max_regions:
        return None
    a = greedy_action(model, region)
    return a if model.smdp.n_sa(region, a) >= min_visits else None


def _failure(config: StrategyConfig) -> Heuristic:
    from swarm.strategy.failure_heuristic import FailureHeuristic

    return FailureHeuristic(config)


def _transition(config: StrategyConfig) -> Heuristic:
    from swarm.strategy.transition_heuristic import TransitionHeuristic

    return TransitionHeuristic(config)


def _reward(config: StrategyConfig) -> Heuristic:
    from swarm.strategy.reward_heuristic import RewardHeuristic

    return RewardHeuristic(config)


def _simplification(config: StrategyConfig) -> Heuristic:
    from swarm.strategy.simplification_heuristic import SimplificationHeuristic

    return SimplificationHeuristic(config)


_REGISTRY: dict[str, Callable[[StrategyConfig], Heuristic]] = {
    "failure": _failure,
    "transition": _transition,
    "reward": _reward,
    "simplification": _simplification,
}


def make_heuristics(config: StrategyConfig) -> list[Heuristic]:
    """The heuristics named in `config.heuristics`, in that order."""
    missing = [n for n in config.heuristics if n not in _REGISTRY]
    if missing:
        raise StrategyError(f"strategy.heuristics: {missing[0]!r} is not implemented yet; "
                            f"available: {', '.join(_REGISTRY)}")
    return [_REGISTRY[n](config) for n in config.heuristics]
