"""What affordance networks cost (issue: learn one network from 100 and 500 object rows; D_AN
between two networks).

The layer reads no clock, so the caller hands in the timer:

    import time
    from swarm.affordance.bench import bench_affordance
    bench_affordance(timer=time.perf_counter)

The workload: rows of the four affordances of §9.7.1.2 sampled from a known network
(seizable -> pushable <- liftable, pushable -> pullable) with `unknown` of the values set to ⊥,
learned by structural EM (`learn_network`: E-step, exact BIC structure, K2 parameters, two
starts); D_AN (Eq. 9.29) between networks learned from two samples. The first learning, which
imports pgmpy (about 1.5 s), is not timed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from swarm.affordance.distance import d_an
from swarm.affordance.network import learn_network
from swarm.affordance.table import AFFORDANCES


def sample_rows(n: int, rng: np.random.Generator, unknown: float = 0.0) -> np.ndarray:
    """n rows of the workload network, a fraction `unknown` of the values ⊥ (nan)."""
    a1, a2 = rng.random(n) < 0.5, rng.random(n) < 0.5
    a3 = rng.random(n) < np.select([a1 & a2, a1 | a2], [0.95, 0.6], 0.05)
    a4 = rng.random(n) < np.where(a3, 0.85, 0.1)
    rows = np.stack([a1, a2, a3, a4], axis=1).astype(float)
    rows[rng.random(rows.shape) < unknown] = np.nan
    return rows


def bench_affordance(seed: int = 0, timer: Callable[[], float] | None = None,
                     sizes: Sequence[int] = (100, 500), unknown: float = 0.2, reps: int = 5) -> dict:
    """Median and max seconds per network learned for each size, EM iterations, D_AN in us."""
    if timer is None:
        raise ValueError("bench_affordance needs a timer (the layer reads no clock)")
    rng = np.random.default_rng(seed)
    learn_network(AFFORDANCES, sample_rows(20, rng, unknown))  # imports pgmpy
    out: dict = {"unknown": unknown, "reps": reps, "learn": []}
    nets = []
    for n in sizes:
        times, iters = [], []
        for _ in range(reps):
            rows = sample_rows(n, rng, unknown)
            t0 = timer()
            net, it = learn_network(AFFORDANCES, rows)
            times.append(timer() - t0)
            iters.append(it)
            nets.append(net)
        out["learn"].append({"rows": n, "median_ms": 1e3 * float(np.median(times)),
                             "max_ms": 1e3 * float(np.max(times)),
                             "iterations_median": float(np.median(iters))})
    pairs = [(nets[i], nets[(i + 1) % len(nets)]) for i in range(len(nets))]
    t0 = timer()
    rounds = 200
    for _ in range(rounds):
        for a, b in pairs:
            d_an(a, b, 0.5)
    out["d_an_us"] = 1e6 * (timer() - t0) / (rounds * len(pairs))
    return out
