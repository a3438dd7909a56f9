"""One seed fans out to the world and every robot (STYLE.md, rule 6).

`numpy.random.SeedSequence(seed).spawn(1 + n_robots)`: child 0 seeds the world, child i + 1
the i-th robot in the scenario's order. A restarted robot gets the same stream again.
"""

from __future__ import annotations

import numpy as np


def world_rng(seed: int, n_robots: int) -> np.random.Generator:
    """Generator of the world process."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1 + n_robots)[0])


def robot_rng(seed: int, n_robots: int, index: int) -> np.random.Generator:
    """Generator of the robot at position `index` in the scenario."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1 + n_robots)[1 + index])
