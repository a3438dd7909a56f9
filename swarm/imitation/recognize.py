"""RECOGNIZE and RETRIEVE (§8.4, Alg. 2 and 3, Eq. 8.16–8.25): the imitator explains an observed
episode with its own strategy's regions and its own skills.

Inputs are plain arrays, so the algorithm is pure and testable on constructed SMDPs:
- O^D, the demonstrator-centric strategy observations (N, d) and their times (N,);
- the votes P_a(o_t | o_{t-1}) of the imitator's skills (N, A), `swarm.imitation.votes`;
- a `StrategyView`: the imitator's stored observations with their region labels (for P(o|s),
  Eq. 8.16, 8.17) and its transition probabilities T(s', a, s) (Eq. 8.21).

Where the thesis leaves a choice, ours (each also named where it is made):
- Ticks, not SMDP steps: the window holds one observation per control tick while an SMDP action
  lasts many. T(s', a, s') is the probability that an action *ends* in its start region; applied on
  every tick it would make a path's probability shrink with the action's length in ticks. So on a
  tick the region persists with weight 1 and changes from s' to s != s' with T(s', a_{t-1}, s)
  (Eq. 8.22 otherwise as printed, with a_{t-1} the step's best-voted skill as in Alg. 2 line 10).
- T for a pair (s', a) the imitator never tried is unknown: we take it uniform over the regions,
  so a demonstration can show the imitator transitions it has not made itself.
- Probabilities are multiplied in log space with floors (`P_FLOOR`) so a long window neither
  underflows nor dies on one zero.
- RETRIEVE condenses the best path into runs of equal regions (Eq. 8.24): one interaction per run,
  from the run's first tick to the next run's first tick (the last run to the window's end), its
  action a_ml by Eq. 8.19/8.20 over the run's steps. By default the imitator then joins the
  consecutive runs of one skill into one interaction (`merge_action_runs`, `imitator.condense`).
  Alg. 3 walks back from the best final region as printed; it labels each run's time span with
  the region before it, which we read as an off-by-one in the pseudo-code.
- Alg. 2 line 11 writes "max_a P_a(o_t | s_t = s)"; we read it as P(o_t | s_t = s) of Eq. 8.17.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from swarm.imitation.votes import transition_votes

P_FLOOR = 1e-9
"""Smallest probability used for P(o|s) and T (ours): keeps log-space products finite."""


@dataclass(frozen=True)
class StrategyView:
    """What recognition needs of the imitator's strategy (a snapshot, plain arrays)."""

    regions: tuple[int, ...]
    """Region ids S, in the order of T's axes."""
    observations: np.ndarray
    """Stored observations (n, d), raw units."""
    labels: np.ndarray
    """Region id of each stored observation (n,)."""
    scale: np.ndarray
    """Per-dimension scale of the abstraction's metric (d,)."""
    T: np.ndarray
    """T[a, i, j] = T(S[i], a, S[j]), rows of untried pairs uniform."""

    def __post_init__(self) -> None:
        n_r = len(self.regions)
        if self.T.ndim != 3 or self.T.shape[1:] != (n_r, n_r):
            raise ValueError(f"T must be (actions, {n_r}, {n_r}), got {self.T.shape}")
        if len(self.observations) != len(self.labels):
            raise ValueError("one label per stored observation")


@dataclass(frozen=True)
class Step:
    """One recognised interaction ((t, o, s), a, (t', o', s')) of Eq. 8.14, by window index."""

    start: int
    end: int
    region: int
    action: int
    next_region: int


def observation_likelihood(view: StrategyView, obs: np.ndarray, k: int) -> np.ndarray:
    """P(o_t | s_t = s) of Eq. 8.17 for every observation and region: (N, R).

    The k stored observations nearest to o_t (in the abstraction's scaled metric) vote for their
    regions with weight ||o_t - o_hat||^-2. An exact match takes all the weight (its distance is
    0), shared equally if several coincide."""
    obs = np.atleast_2d(np.asarray(obs, dtype=float))
    n_r = len(view.regions)
    out = np.zeros((len(obs), n_r))
    if len(view.observations) == 0:
        return np.full((len(obs), n_r), 1.0 / max(n_r, 1))
    k = min(k, len(view.observations))
    tree = cKDTree(view.observations / view.scale)
    d, idx = tree.query(obs / view.scale, k=k)
    d, idx = d.reshape(len(obs), k), idx.reshape(len(obs), k)
    exact = d <= 1e-12
    with np.errstate(divide="ignore"):
        w = np.where(exact.any(axis=1, keepdims=True), exact.astype(float), d ** -2.0)
    col = {r: i for i, r in enumerate(view.regions)}
    cols = np.vectorize(col.__getitem__, otypes=[np.intp])(view.labels[idx])
    np.add.at(out, (np.repeat(np.arange(len(obs)), k), cols.ravel()), w.ravel())
    return out / out.sum(axis=1, keepdims=True)


def _viterbi(log_p_obs: np.ndarray, log_t: np.ndarray, best_action: np.ndarray,
             start: int, end: int) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 8.22/8.23 over ticks start..end: returns (log V at `end`, phi) with phi[t] the best
    predecessor of each region at tick t (phi[start] unused)."""
    n_r = log_p_obs.shape[1]
    phi = np.zeros((end - start + 1, n_r), dtype=np.intp)
    v = log_p_obs[start].copy()  # Eq. 8.23: no initial state probabilities
    stay = np.arange(n_r)
    for t in range(start + 1, end + 1):
        trans = log_t[best_action[t]].copy()  # trans[i, j]: s_i -> s_j
        trans[stay, stay] = 0.0  # the region persists within an action (module docstring)
        cand = v[:, None] + trans
        phi[t - start] = cand.argmax(axis=0)
        v = cand[phi[t - start], stay] + log_p_obs[t]
    return v, phi


def _retrieve(v_end: np.ndarray, phi: np.ndarray, start: int, end: int,
              step_votes: np.ndarray, times: np.ndarray, regions: Sequence[int],
              min_steps: int = 1) -> list[Step]:
    """Alg. 3: back-trace the best path from the best final region, condense it into runs of at
    least `min_steps` steps (the first run may be shorter)."""
    path = np.empty(end - start + 1, dtype=np.intp)
    path[-1] = int(np.argmax(v_end))
    for t in range(end, start, -1):
        path[t - start - 1] = phi[t - start, path[t - start]]
    changes = [0] + [i for i in range(1, len(path)) if path[i] != path[i - 1]]
    # a run of fewer than min_steps steps after the first joins the run before it (ours): the
    # tick of a delivery is often a new region (no longer holding), and as a run of its own it
    # became a 0.1-s interaction that took the delivery's reward from the carry
    changes = [c for j, c in enumerate(changes)
               if j == 0 or (changes[j + 1] if j + 1 < len(changes) else len(path) - 1) - c >= min_steps]
    steps = []
    for j, c in enumerate(changes):
        a, b = start + c, (start + changes[j + 1]) if j + 1 < len(changes) else end
        if b <= a:
            continue
        action = int(np.argmax(transition_votes(step_votes, times, a, b)))
        steps.append(Step(a, b, int(regions[path[c]]), action, int(regions[path[b - start]])))
    return steps


def merge_action_runs(trace: Sequence[Step]) -> list[Step]:
    """Consecutive interactions of one trace with the same skill as one interaction, from the
    first one's start and region to the last one's end and next region (`imitator.condense =
    "action"`, the imitator's default; see `swarm.imitation.imitator`)."""
    out: list[Step] = []
    for st in trace:
        if out and out[-1].action == st.action and out[-1].end == st.start:
            last = out[-1]
            out[-1] = Step(last.start, st.end, last.region, st.action, st.next_region)
        else:
            out.append(st)
    return out


def recognize(view: StrategyView, obs: np.ndarray, times: np.ndarray, step_votes: np.ndarray,
              theta_obs: float, k: int = 5, min_steps: int = 1) -> list[list[Step]]:
    """Alg. 2: the understood state transitions of an observed episode, as separate traces.

    A step whose best vote is below theta_obs is not understood; it ends the current trace
    (Eq. 8.25) and recognition restarts at the next step that is understood again. A stretch of
    fewer than `min_steps` understood steps is no trace (one observation contains no transition;
    ours: the caller may ask for more, a lone voted step being noise), and a run of one region
    shorter than `min_steps` steps joins the run before it (`_retrieve`)."""
    obs = np.atleast_2d(np.asarray(obs, dtype=float))
    times = np.asarray(times, dtype=float)
    step_votes = np.asarray(step_votes, dtype=float)
    n = len(obs)
    if not (len(times) == n and step_votes.shape[0] == n):
        raise ValueError("one time and one row of votes per observation")
    if n < 2 or not view.regions or step_votes.shape[1] != view.T.shape[0]:
        if n >= 2 and view.regions and step_votes.shape[1] != view.T.shape[0]:
            raise ValueError(f"votes for {step_votes.shape[1]} skills, T for {view.T.shape[0]}")
        return []
    log_p_obs = np.log(np.maximum(observation_likelihood(view, obs, k), P_FLOOR))
    log_t = np.log(np.maximum(view.T, P_FLOOR))
    best_action = step_votes.argmax(axis=1)
    best = step_votes.max(axis=1)
    understood = (best >= theta_obs) & (best > 0)  # a row of zeros explains nothing
    understood[0] = False
    traces: list[list[Step]] = []
    t = 1
    while t < n:
        if not understood[t]:
            t += 1
            continue
        start = t - 1  # the understood step runs from o_{t-1} to o_t
        end = t
        while end + 1 < n and understood[end + 1]:
            end += 1
        if end - start >= min_steps:
            v_end, phi = _viterbi(log_p_obs, log_t, best_action, start, end)
            trace = _retrieve(v_end, phi, start, end, step_votes, times, view.regions, min_steps)
            if trace:
                traces.append(trace)
        t = end + 1
    return traces


def timeline(step_votes: np.ndarray, theta_obs: float, min_steps: int = 1) -> list[tuple[int, int, int]]:
    """What the imitator saw, step by step (Figs. 8.7, 8.8): runs of steps with the same best-voted
    skill, or -1 where no skill reaches theta_obs (not understood), as (first observation, last
    observation, skill). Runs shorter than `min_steps` steps join the run before them."""
    v = np.asarray(step_votes, dtype=float)
    if len(v) < 2:
        return []
    label = np.where(v[1:].max(axis=1) >= theta_obs, v[1:].argmax(axis=1), -1)
    runs: list[list[int]] = []  # [start step, end step, label]
    for t, lab in enumerate(label.tolist(), start=1):
        if runs and runs[-1][2] == lab:
            runs[-1][1] = t
        else:
            runs.append([t, t, lab])
    merged: list[list[int]] = []
    for r in runs:
        if merged and (r[1] - r[0] + 1 < min_steps or merged[-1][2] == r[2]):
            merged[-1][1] = r[1]
        else:
            merged.append(r)
    return [(a - 1, b, lab) for a, b, lab in merged]


def transition_matrix(regions: Sequence[int], n_actions: int, p) -> np.ndarray:
    """T[a, i, j] from a callable p(s2, s, a) -> probability (nan or 0-row = untried: uniform)."""
    n_r = len(regions)
    out = np.zeros((n_actions, n_r, n_r))
    for a in range(n_actions):
        for i, s in enumerate(regions):
            row = np.array([p(s2, s, a) for s2 in regions], dtype=float)
            total = row.sum() if np.all(np.isfinite(row)) else 0.0
            out[a, i] = row / total if total > 0 else 1.0 / n_r
    return out



def view_of(strategy) -> StrategyView:
    """The `StrategyView` of a `swarm.strategy.Strategy` (a snapshot): its stored observations
    with their regions (Eq. 8.17) and T(s', a, s) from its SMDP's counts (Eq. 8.21)."""
    model = strategy.model
    obs, labels = model.abstraction.points()
    regions = tuple(int(r) for r in model.abstraction.regions)
    if not regions:  # no experience yet: one region holds every state (§5.4's start)
        return StrategyView((0,), np.zeros((0, obs.shape[1])), np.zeros(0, dtype=np.int64),
                            model.abstraction.scale.copy(), np.ones((strategy.n_actions, 1, 1)))
    smdp = model.smdp

    def p(s2: int, s: int, a: int) -> float:
        return smdp.p(s2, s, a) if smdp.n_sa(s, a) else 0.0

    return StrategyView(regions, obs, labels, model.abstraction.scale.copy(),
                        transition_matrix(regions, strategy.n_actions, p))
