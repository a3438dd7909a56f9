"""The reward split of Eq. 5.11 (§5.3): transition reward r and reward rate rho from mu-dot.

    (r, rho) = (-mu_dot, 0)   if |mu_dot| > theta_R
               (0, -mu_dot)   otherwise

with mu_dot = Delta mu / Delta t, the change of the motivation over the step. Sign: the reward is
positive when mu falls, i.e. when the drive state approaches the well-being region (§4.3: "a
positive reinforcement is given to the strategy layer, whenever the motivational state approaches
the zero vector"; negative in the opposite case).

Departure, for the transition branch: r is the integral of -mu_dot over the step, -Delta mu,
not the rate -Delta mu / Delta t itself. A transition reward is a one-time quantity (§5.3: "the
one time reward for transferring the robot from [...] s [...] to [...] s'"), and read literally
it would scale with the control period (a fall of 10 in a 0.1-s tick would pay 100, in a 0.05-s
tick 200); the thesis' figures are per event ("a positive transition reward of 100", §7.1; "a
positive reward of 10 is given for collecting an object", §8.6.1). With this reading both
branches carry the same reward per step: r = rho * Delta t = -Delta mu. The threshold test is on
mu_dot as printed. A change with Delta t = 0 (no elapsed time) is a jump, hence a transition.

Refinement: a drive's time-dependent excitation (§4.2.1) is a rate by construction. On a step
where mu jumps, the known excitation rate e stays in rho and only the rest is the transition
reward: (r, rho) = (-(Delta mu - e * Delta t), -e). So a delivery worth 20 pays r = 20, not
20 - e * Delta t; the reward over the step is still -Delta mu.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from swarm.motivation.config import THRESHOLD_REWARD as THRESHOLD_REWARD  # the default theta_R


def split_reward(mu_prev: ArrayLike, mu: ArrayLike, dt: float, threshold_reward: float,
                 excitation: ArrayLike = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Transition reward r and reward rate rho per drive, Eq. 5.11 (r per step, see module doc).

    `mu_prev`, `mu`: motivation vectors at the start and end of a step of `dt` simulated seconds;
    `threshold_reward`: theta_R, per second; `excitation`: each drive's excitation rate, kept in
    rho on a jump. Returns (r, rho), arrays shaped like `mu`."""
    if not math.isfinite(dt) or dt < 0.0:
        raise ValueError(f"dt must be finite and >= 0, got {dt!r}")
    if not math.isfinite(threshold_reward) or threshold_reward <= 0.0:
        raise ValueError(f"threshold_reward must be finite and > 0, got {threshold_reward!r}")
    d_mu = np.asarray(mu, dtype=float) - np.asarray(mu_prev, dtype=float)
    if dt == 0.0:
        return -d_mu + 0.0, np.zeros_like(d_mu)  # + 0.0: no -0.0 for an unchanged drive
    mu_dot = d_mu / dt
    e = np.broadcast_to(np.asarray(excitation, dtype=float), d_mu.shape)
    jump = np.abs(mu_dot) > threshold_reward
    r = np.where(jump, -(d_mu - e * dt), 0.0) + 0.0
    rho = np.where(jump, -e, -mu_dot) + 0.0
    return r, rho
