"""The overall well-being the robot shows on its LED (§4.3, §8.5).

§4.3: "The motivation value in this motivation layer can be used to express the robot's overall
well-being to the other robots"; §8.5: the imitator normalises "the observed drive state
expression mu^D with respect to its minimum mu^D_min and maximum mu^D_max for each demonstrator
robot individually" (Eq. 8.29). The thesis fixes no formula, so:

    wellbeing = -||mu^p||_2

the negated Euclidean length of the prioritisation vector of Eq. 4.5, i.e. minus the distance of
the (scaled) drive state to the well-being region (Fig. 4.2). 0 means every drive is satisfied;
the more negative, the further the robot is from its goals. Higher is better, as the protocol
and the world's LED colour (red low, yellow at 0) read it. It is linear in mu for a single drive
and not squashed into a bounded range, because Eq. 8.29 is a linear rescaling: an observer
recovers a demonstrator's drive state as -LED up to the calibrated scale, and a fall of 10,000
stays 500 times a fall of 20, which a bounded transform would not keep.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def wellbeing(mu_p: ArrayLike) -> float:
    """Overall well-being for the LED: -||mu^p||_2 (0 = all drives satisfied), §4.3, §8.5."""
    return -float(np.linalg.norm(np.asarray(mu_p, dtype=float))) + 0.0
