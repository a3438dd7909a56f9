"""Exploration by failure rate, P_f(a|s) of Fig. 5.4 (§5.7), made greedy in the limit.

Fig. 5.4 is a plot that the text of the thesis describes only in words: "the probability of
choosing action a in state s dependent on the failure rate of that action [f = |failure traces| /
|all traces|] ... parametrized by epsilon, which specifies the probability of random actions in
the border cases f = 0 and f = 1 and determines the probability interpolation of f in (0, 1)".
We read it as the replacement of Boltzmann's temperature by the failure rate: the greedy action
a* = pi(s) is chosen with

    P_f(a*|s) = (1 - epsilon) - (1 - 2 epsilon) f(s, a*),

the line from 1 - epsilon at f = 0 (an action that never fails: random actions with probability
epsilon) to epsilon at f = 1 (an action that always fails is chosen only as often as a random
one); otherwise one of the other actions is drawn uniformly. An action never tried in s has
f = 0. The other reading of the sentence, random actions with probability epsilon at both ends
and most exploration at f = 1/2, would not explore more when the greedy skill keeps failing,
which is what §5.7 asks the failure rate for; the failure heuristic (Eq. 5.27) already treats
0 < f < 1 as "split the region".

GLIE (§5.7, [113]): with a constant epsilon the policy is never greedy in the limit, so epsilon
decays per region as epsilon(s) = epsilon * c / (c + n(s)), n(s) being the transitions recorded
from s and c = `epsilon_visits` (Singh et al.'s c/n(s) schedule, shifted to start at epsilon).
Its sum over visits diverges, so every action is still tried infinitely often. Together with
the failure heuristic driving f of greedy actions to 0 or 1, the policy becomes greedy where the
greedy action works.
"""

from __future__ import annotations

import numpy as np


def greedy_probability(failure_rate: float, epsilon: float) -> float:
    """P_f(a*|s): probability of the greedy action given its failure rate f (Fig. 5.4)."""
    f = min(max(float(failure_rate), 0.0), 1.0)
    return (1.0 - epsilon) - (1.0 - 2.0 * epsilon) * f


def decayed_epsilon(epsilon: float, visits: int, epsilon_visits: float | None) -> float:
    """epsilon(s) = epsilon * c / (c + n(s)) (GLIE); epsilon itself when c is None."""
    if epsilon_visits is None:
        return float(epsilon)
    return float(epsilon) * epsilon_visits / (epsilon_visits + max(int(visits), 0))


def action_probabilities(greedy: int, failure_rate: float, epsilon: float,
                         n_actions: int) -> np.ndarray:
    """The distribution P_f(.|s) over all actions: P_f(a*|s) for a*, the rest uniform."""
    if n_actions == 1:
        return np.ones(1)
    pg = greedy_probability(failure_rate, epsilon)
    p = np.full(n_actions, (1.0 - pg) / (n_actions - 1))
    p[greedy] = pg
    return p


def choose_action(greedy: int, failure_rate: float, epsilon: float, n_actions: int,
                  rng: np.random.Generator) -> tuple[int, bool]:
    """Draw an action from P_f(.|s); returns (action, whether it is not the greedy one)."""
    if n_actions == 1 or rng.random() < greedy_probability(failure_rate, epsilon):
        return int(greedy), False
    other = int(rng.integers(n_actions - 1))
    return (other + 1 if other >= greedy else other), True


def choose_among(greedy: int, failure_rate: float, epsilon: float, candidates: np.ndarray,
                 rng: np.random.Generator) -> tuple[int, bool]:
    """`choose_action` over the available actions `candidates` (ascending, `greedy` among them):
    P_f(a*|s) for the greedy one, the rest uniform among the other candidates."""
    if len(candidates) == 1 or rng.random() < greedy_probability(failure_rate, epsilon):
        return int(greedy), False
    others = candidates[candidates != greedy]
    return int(others[rng.integers(len(others))]), True
