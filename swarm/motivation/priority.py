"""Drive prioritisation, Eq. 4.5 (§4.2.2), and the choice of the active drive (§5).

mu^p_i = w_i * max(0, mu_i - mu_i^theta): how far drive i is from its well-being region, scaled
by its priority w_i ("in order to model a hierarchy of needs, the different drives can be
prioritized by means of an according scaling", §4.2.2). A satisfied drive (mu_i < mu_i^theta)
has mu^p_i = 0.

The active drive is the least satisfied one, the largest mu^p_i (§5: "A simple approach is to
choose the drive with the least satisfied motivation"). Ties, including all drives satisfied,
go to the drive declared first, so the declaration order is the order of precedence.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def prioritisation(mu: ArrayLike, thresholds: ArrayLike, priorities: ArrayLike) -> np.ndarray:
    """Prioritisation vector mu^p, Eq. 4.5, scaled by priority (§4.2.2)."""
    mu = np.asarray(mu, dtype=float)
    return np.asarray(priorities, dtype=float) * np.maximum(0.0, mu - np.asarray(thresholds, float))


def active_drive(mu_p: ArrayLike) -> int:
    """Index of the least satisfied drive: largest mu^p, the first one on ties (§5)."""
    mu_p = np.asarray(mu_p, dtype=float)
    if mu_p.size == 0:
        raise ValueError("no drives")
    return int(np.argmax(mu_p))  # argmax returns the first maximum
