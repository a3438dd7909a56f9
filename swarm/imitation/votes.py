"""Votes of the imitator's own skills on an observed change (§8.4.2, Eq. 8.18, 8.19).

Each skill a judges an observation step <o_{t-1}, o_t> by its progress function f_p^a (Eq. 6.5):
it votes higher the more the step advanced it and the nearer it is to its optimum 1, nothing once
it has reached its optimum (within eps_a), and nothing for steps that moved it away.

Where the thesis is ambiguous, our choice:
- Eq. 8.18 as printed gives the vote when 1 - f_p(o_t) < eps and 0 otherwise, while the text
  before it says a skill "within a given tolerance range eps_a around the optimal value 1 ...
  delivers a vote of zero". We follow the text: vote 0 when 1 - f_p(o_t) < eps_a.
- f_p takes two perceptions (Def. 6.5: the start of the skill and now). An observed skill's start
  is unknown; we evaluate f_p(o_first, o_t) with o_first the first observation of the window
  (for the "decrease" control function of §7.3, Eq. 7.5, f_p depends on o_t only).
- eps_a "can be derived while skill a was learned: it is dependent on the overall variance while
  executing the skill": we take one tolerance for every skill (config `vote_tolerance`).
"""

from __future__ import annotations

import numpy as np


def votes(progress: np.ndarray, tolerance: float) -> np.ndarray:
    """P_a(o_t | o_{t-1}) of Eq. 8.18 for every step and skill at once.

    `progress` is (N, A): f_p^a of observation t for skill a. Returns (N, A) with row 0 zero (no
    previous observation)."""
    f = np.asarray(progress, dtype=float)
    if f.ndim != 2:
        raise ValueError(f"progress must be (observations, skills), got shape {f.shape}")
    out = np.zeros_like(f)
    if len(f) < 2:
        return out
    prev, now = f[:-1], f[1:]
    gap = 1.0 - now
    working = gap >= tolerance
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(working, (now - prev) / np.where(working, gap, 1.0), 0.0)
    out[1:] = np.nan_to_num(np.clip(v, 0.0, 1.0), nan=0.0)  # a skill that cannot see its object: no vote
    return out


def transition_votes(step_votes: np.ndarray, times: np.ndarray, start: int, end: int) -> np.ndarray:
    """P_a(s_{t2} | s_{t1}) of Eq. 8.19 for every skill: votes of the steps in (start, end]
    summed and divided by the time span t_end - t_start (seconds). Shape (A,)."""
    span = float(times[end] - times[start])
    total = step_votes[start + 1:end + 1].sum(axis=0)
    return total / span if span > 0 else total
