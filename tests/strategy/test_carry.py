"""The strategy converges on the rich option of a collect-and-deliver SMDP (issue: robots that
learn in company), alone, with half of its experience imported (Fig. 8.9) and with an agent
that takes the object away now and then.

The SMDP (tests/strategy/carry.py): two cheap, near, reliable bases and one rich, far base that
fails 30 % of the time. What broke it (measured with the thesis' reading of the split
heuristics, `split_depth = 0`): the failure heuristic (Eq. 5.27) split the regions where the rich
carry was greedy by outcome, failed observations against succeeded ones, although the failure is
chance and the same everywhere; the "failed" half then had Q(rich) = 0 from its own members and
another base became greedy there (2, 7 and 0 of 10 seeds, before the fetch skill failed while
holding; 6, 10 and 4 after). With the split groups re-drawn as far as the observations can tell
them apart (a depth-2 tree and a chi-square test, `supported_groups`), chance failures no longer
split, and the one distinction that matters, holding or not, is what the splits find.
"""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest

from swarm.strategy import Strategy, StrategyConfig
from swarm.strategy.connected import supported_groups
from tests.strategy.carry import FETCH, RICH, CarryWorld, demonstration


def learn(seed: int, steps: int = 600, imports: bool = False, interference: float = 0.0,
          **config) -> tuple[Strategy, CarryWorld]:
    rng = np.random.default_rng(seed)
    world = CarryWorld(np.random.default_rng(seed + 1000), interference=interference)
    strategy = Strategy(3, 4, StrategyConfig(**config))
    strategy.observe(world.obs)
    a = strategy.act(world.obs, rng)
    for i in range(steps):
        o, d, reward, failed = world.step(a)
        strategy.observe(o, reward, d, failed, action=a, rng=rng)
        if imports and i % 6 == 0:  # about as many imported interactions as own ones
            strategy.import_episode(*demonstration(np.random.default_rng(seed * 7919 + i)), rng=rng)
        a = strategy.act(o, rng)
    return strategy, world


@functools.cache
def _learned(seed: int) -> tuple[Strategy, CarryWorld]:
    return learn(seed)


def learned_alone(seed: int) -> tuple[Strategy, CarryWorld]:
    """`learn(seed)`, learned once for the tests that read it; each gets its own copy (the
    world's generator draws the holding observations), so test order does not matter."""
    return copy.deepcopy(_learned(seed))


def greedy_share(strategy: Strategy, observations: np.ndarray, action: int) -> float:
    return float(np.mean([strategy.greedy_action(o) == action for o in observations]))


CASES = {"alone": {}, "imports": {"imports": True}, "interference": {"interference": 0.1}}


@pytest.mark.timeout(900)
@pytest.mark.parametrize("case", list(CASES))
def test_the_rich_option_is_greedy_while_holding_in_nine_of_ten_seeds(case):
    wins, shares = 0, []
    for seed in range(10):
        strategy, world = learned_alone(seed) if case == "alone" else learn(seed, **CASES[case])
        share = greedy_share(strategy, world.holding_observations(50), RICH)
        shares.append(round(share, 2))
        wins += share > 0.5
    print(f"{case}: rich greedy in most holding states in {wins}/10 seeds {shares}")
    assert wins >= 9


@pytest.mark.timeout(900)
def test_the_abstraction_tells_holding_from_not_holding():
    separated = 0
    for seed in range(10):
        strategy, world = learned_alone(seed)
        empty = np.stack([np.full(50, 1.5), np.linspace(0.5, 3.0, 50), np.arange(50) % 2.0], 1)
        holding = world.holding_observations(50)
        fetch_empty = greedy_share(strategy, empty, FETCH)
        rich_holding = greedy_share(strategy, holding, RICH)
        separated += fetch_empty > 0.5 and rich_holding > 0.5
    assert separated >= 9


@pytest.mark.timeout(900)
@pytest.mark.parametrize("case", ["alone", "interference"])
def test_the_thesis_reading_of_the_splits_fails_here(case):
    """The same SMDP with split groups as the outcomes give them (the cause, kept as config)
    misses the 9 of 10 seeds: 6 and 4 with untried actions at initial_q, 8 and 8 with them
    valued by what they did elsewhere (sweeping.py), which makes up for some of the bad splits."""
    wins = sum(greedy_share(s, w.holding_observations(50), RICH) > 0.5
               for s, w in (learn(seed, split_depth=0, **CASES[case]) for seed in range(10)))
    assert wins < 9


def test_supported_groups_drops_a_chance_partition_and_keeps_a_real_one():
    rng = np.random.default_rng(0)
    obs = np.stack([np.where(np.arange(400) < 200, 0.0, rng.uniform(0.3, 3.0, 400)),
                    rng.uniform(0.5, 3.0, 400)], 1)
    of = lambda ids: obs[ids]  # noqa: E731
    ids = np.arange(400)
    chance = rng.random(400) < 0.3  # fails anywhere, 30 % of the time
    assert len(supported_groups((ids[chance], ids[~chance]), of, 2, 10)) == 1
    # holding (first 200) fail 80 % of the time, the others 10 %: the split is the holding one
    real = np.where(ids < 200, rng.random(400) < 0.8, rng.random(400) < 0.1)
    groups = supported_groups((ids[real], ids[~real]), of, 2, 10)
    assert len(groups) == 2
    assert sorted(len(g) for g in groups) == [200, 200]
    assert supported_groups((ids[real], ids[~real]), of, 0, 10)[0].tolist() == ids[real].tolist()
