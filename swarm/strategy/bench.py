"""What one strategy step costs (STYLE.md rule 12): observe + act at a given experience size.

The layer reads no clock, so the caller hands in the timer:

    import time
    from swarm.strategy.bench import bench_strategy
    bench_strategy(timer=time.perf_counter)

The workload is a synthetic continuous task shaped like §7.2's I_s = (d_g, alpha_g, d_q, alpha_q):
a point robot in a 10 m square arena with four noisy move actions, a goal disc that pays a
transition reward of 100 and puts the robot back at a random spot, a reward rate of -0.1 per
second, and a failure when it bumps into the wall. The strategy runs with the default config
(failure and transition heuristics on) and the horizon theta_M set to the size, so during the
measured steps the experience holds exactly `size` interactions and every step also drops one
(§5.5.5). Each measured step is one `observe` (record, heuristics, sweeping) plus one `act`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from swarm.strategy.config import StrategyConfig
from swarm.strategy.strategy import Strategy

_MOVES = np.array([(0.0, 0.5), (0.5, 0.0), (0.0, -0.5), (-0.5, 0.0)])
_GOAL = np.array([8.0, 8.0])
_OBJECT = np.array([3.0, 7.0])


class _Arena:
    """The synthetic task: position in [0, 10]^2, goal disc of radius 1 at (8, 8)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.pos = rng.uniform(0.5, 9.5, 2)

    def observation(self) -> np.ndarray:
        g, q = _GOAL - self.pos, _OBJECT - self.pos
        return np.array([np.hypot(*g), np.arctan2(g[1], g[0]), np.hypot(*q), np.arctan2(q[1], q[0])])

    def step(self, action: int) -> tuple[float, float, float, bool]:
        """(r, rho, duration, failed) of one action."""
        new = self.pos + _MOVES[action] + self.rng.normal(0.0, 0.1, 2)
        failed = bool(np.any(new < 0.0) or np.any(new > 10.0))
        self.pos = np.clip(new, 0.0, 10.0)
        duration = float(self.rng.uniform(0.8, 1.2))
        if np.hypot(*(self.pos - _GOAL)) < 1.0:
            self.pos = self.rng.uniform(0.5, 9.5, 2)
            return 100.0, -0.1, duration, failed
        return 0.0, -0.1, duration, failed


def bench_strategy(sizes: Sequence[int] = (1000, 5000, 10000), seed: int = 0, *,
                   timer: Callable[[], float], steps: int = 500,
                   config: StrategyConfig | None = None) -> list[dict]:
    """Median and p99 wall time (ms) of one observe + act at each experience size."""
    out = []
    for size in sizes:
        rng = np.random.default_rng([seed, size])
        cfg = dataclasses.replace(config or StrategyConfig(), horizon=int(size),
                                  observation_scale=(1.0, np.pi, 1.0, np.pi))
        strategy = Strategy(4, len(_MOVES), cfg)
        arena = _Arena(rng)
        o = arena.observation()
        strategy.observe(o)
        times = []
        for k in range(size + steps):
            t0 = timer() if k >= size else 0.0
            a = strategy.act(o, rng)
            r, rho, d, failed = arena.step(a)
            o = arena.observation()
            strategy.observe(o, (r, rho), d, failed, a, rng)
            if k >= size:
                times.append(timer() - t0)
        ms = np.asarray(times) * 1e3
        status = strategy.status()
        out.append({
            "size": int(size), "steps": int(steps),
            "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "mean_ms": float(ms.mean()), "max_ms": float(ms.max()),
            "regions": int(status["regions"]), "splits": int(status["splits"]),
            "experience": int(status["experience"]),
        })
    return out
