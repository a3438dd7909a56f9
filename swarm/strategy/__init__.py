"""Strategy layer (§5): experience, adaptive regions, SMDP, prioritized sweeping, exploration.

One `Strategy` per motivation. The layer is pure: no I/O, no clock (durations and times come in
as data), randomness only from the `numpy.random.Generator` handed in.
"""

from __future__ import annotations

from swarm.strategy.config import StrategyConfig, StrategyError
from swarm.strategy.sampling import SampleTrigger
from swarm.strategy.strategy import Strategy

__all__ = ["SampleTrigger", "Strategy", "StrategyConfig", "StrategyError"]
