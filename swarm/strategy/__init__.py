"""Strategy layer (§5): one `Strategy` per motivation.

| module                  | thesis                             | holds                                     |
|-------------------------|------------------------------------|-------------------------------------------|
| config.py               | §7.2                               | `StrategyConfig` (all parameters)         |
| experience.py           | Eq. 5.1, §5.5.5, Fig. 8.9          | rows (o, a, d, r, rho, f) in episodes     |
| abstraction.py          | §5.4, Eq. 5.21, 5.22               | xi by nearest neighbour, split, merge     |
| smdp.py                 | Eq. 5.15-5.20, 5.23                | n, gamma-hat, sigma_r, sigma_rho, R-hat   |
| sweeping.py             | Eq. 5.15, 5.16, [128]              | V, pi by prioritized sweeping             |
| exploration.py          | §5.7, Fig. 5.4                     | P_f with GLIE epsilon                     |
| sampling.py             | §5.6                               | theta_o, theta_r, theta_t triggers        |
| model.py                | §5.5                               | keeps the parts above consistent          |
| heuristics.py           | §5.5                               | heuristic interface and registry          |
| failure_heuristic.py    | §5.5.2, Eq. 5.27                   | split by failed / succeeded traces        |
| transition_heuristic.py | §5.5.1, Eq. 5.23-5.26              | split by clustering Q(s, a, s')           |
| reward_heuristic.py     | §5.5.3, Eq. 5.28, Alg. 1           | split at a reward-rate variance switch    |
| simplification_heuristic.py | §5.5.4, Eq. 5.29-5.31          | chain and sibling merges                  |
| strategy.py             | §5, Fig. 5.2                       | the facade: observe, act, status, to_dict |
| bench.py                | —                                  | cost of one step (timer handed in)        |

The layer is pure: no I/O, no clock (durations and times come in as data), randomness only
from the `numpy.random.Generator` handed in.

Importing the package is cheap: the names below are resolved on first use (PEP 562), so loading a
scenario (swarm.config, which needs only `swarm.strategy.config`) imports neither the layer nor
scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from swarm.strategy.config import StrategyConfig, StrategyError
    from swarm.strategy.sampling import SampleTrigger
    from swarm.strategy.strategy import Strategy

_WHERE = {"SampleTrigger": "sampling", "Strategy": "strategy", "StrategyConfig": "config",
          "StrategyError": "config"}

__all__ = ["SampleTrigger", "Strategy", "StrategyConfig", "StrategyError"]


def __getattr__(name: str) -> object:
    if name in _WHERE:
        return getattr(importlib.import_module(f"swarm.strategy.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'swarm.strategy' has no attribute {name!r}")
