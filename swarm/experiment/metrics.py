"""Thesis metrics from a run's saved files (pure: data in, data out).

An *episode* is a robot's time from one delivery to the next, the first one from the start of
the run, or of the robot's task when an affordance exploration phase comes first (§8.6.1: "the
time a robot needed to catch one object and deliver it to a base").
Per episode: its duration, the reward under the scenario's base values, the base chosen, the
failure signals within it (grasps lost, late commands) and, where the robot's status carries
them, experience size and number of regions.

Per run and episode index i (over the run's robots): mean time per episode (Figs. 7.3, 8.12,
8.22), mean reward per second of the episode (Figs. 7.4, 8.13, 8.23), share of objects per base
(Figs. 8.14, 8.15, 8.20, 8.21) and goal-choice homogeneity G(X) (Eq. 8.31, 8.32; Fig. 8.18).
Per learner at the end, from its strategy's experience: how well its regions separate holding an
object from not (`holding_separation`, issue 17's "the distinction the task turns on").

Choices where the thesis is silent: the reward of an episode is the value of the base reached
(the collect reward of §8.6.1 belongs to the motivation layer of the learning robots and is
added there); "reward per second" of episode i is its reward divided by its duration; G(X) uses
the natural logarithm (the normalisation by H_max makes the base irrelevant) and X ranges over
the scenario's bases, so |X| is the number of bases, not only those chosen.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

STATUS_KEYS = ("experience", "regions", "merges", "imitation_interactions")
"""RobotStatus.extra keys the learning layers publish: experience size and number of regions
(Figs. 7.2, 8.16, 8.17), merges of the simplification heuristic so far (§5.5.4), interactions
imported by imitation so far (§8.5)."""


@dataclass(frozen=True)
class Episode:
    """One robot's episode: from its previous delivery (or the start) to its next delivery."""

    robot: str
    index: int
    """1 for the first delivery."""
    start: float
    end: float
    base: str
    reward: float
    drops: int = 0
    """Grasps lost (dropped with `slipped`) during the episode: a failure signal."""
    late: int = 0
    """Late commands during the episode."""
    extra: dict[str, float] = field(default_factory=dict)
    """Last robot status before the delivery (experience size, regions, ... when present)."""

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def reward_rate(self) -> float:
        """Reward per second of this episode."""
        return self.reward / self.duration if self.duration > 0 else 0.0


def episodes(events: Iterable[dict], base_values: dict[str, float], robots: Sequence[str],
             statuses: Iterable[dict] = (), task_start: dict[str, float] | None = None
             ) -> list[Episode]:
    """Episodes of every robot from a run's events (and optional status records), in time order.

    A robot that was lost and came back keeps its episode clock running: the time it was away
    counts against the episode, as it would for a robot that broke down in the thesis' runs.
    `task_start` (per robot, seconds): when its task begins (after an affordance exploration
    phase); its first episode starts then, and what it delivered before is no episode.
    """
    by_robot_status: dict[str, list[dict]] = {r: [] for r in robots}
    for st in statuses:
        if st.get("id") in by_robot_status:
            by_robot_status[st["id"]].append(st)
    begin = {r: float((task_start or {}).get(r, 0.0)) for r in robots}
    start = dict(begin)
    drops = {r: 0 for r in robots}
    late = {r: 0 for r in robots}
    count = {r: 0 for r in robots}
    out: list[Episode] = []
    for ev in events:
        r = ev.get("robot", "")
        if r not in start:
            continue
        kind = ev["kind"]
        if float(ev.get("t", 0.0)) < begin[r]:
            continue
        if kind == "dropped" and ev.get("detail", {}).get("slipped"):
            drops[r] += 1
        elif kind == "late":
            late[r] += 1
        elif kind == "delivered":
            count[r] += 1
            t = float(ev["t"])
            extra = _status_before(by_robot_status[r], t)
            out.append(Episode(r, count[r], start[r], t, ev["base"],
                               float(base_values.get(ev["base"], 0.0)), drops[r], late[r], extra))
            start[r], drops[r], late[r] = t, 0, 0
    return out


def _status_before(statuses: list[dict], t: float) -> dict[str, float]:
    last: dict[str, float] = {}
    for st in statuses:
        if st["t"] > t:
            break
        last = dict(st.get("extra", {}))
    return last


def homogeneity(counts: Sequence[float]) -> float:
    """G(X) = (H_max - H(X)) / H_max with H the Shannon entropy of the counts (Eq. 8.31, 8.32).

    `counts` has one entry per possible goal (zeros included), so H_max = log |X|. 1 means every
    object went to one goal, 0 that all goals were chosen equally often. NaN with no objects.
    """
    c = np.asarray(counts, dtype=float)
    if c.sum() <= 0:
        return math.nan
    if len(c) < 2:
        return 1.0
    h_max = math.log(len(c))
    return float((h_max - stats.entropy(c)) / h_max)


def per_index(eps: Sequence[Episode], bases: Sequence[str], max_index: int | None = None
              ) -> dict[str, list[float]]:
    """Per episode index 1..K over the run's robots: mean duration, mean reward rate, base shares
    and G(X). Missing indices (no robot got that far) are NaN."""
    k = max_index or max((e.index for e in eps), default=0)
    out: dict[str, list[float]] = {"index": list(range(1, k + 1)), "time": [], "reward_rate": [],
                                   "homogeneity": [], "drops": [], "experience": [],
                                   "regions": [], "merges": [], "imitation_interactions": []}
    for b in bases:
        out[f"share_{b}"] = []
    for i in range(1, k + 1):
        at = [e for e in eps if e.index == i]
        out["time"].append(_mean([e.duration for e in at]))
        out["reward_rate"].append(_mean([e.reward_rate for e in at]))
        out["drops"].append(_mean([e.drops for e in at]))
        for key in STATUS_KEYS:  # NaN until the learning layers publish them
            out[key].append(_mean([e.extra[key] for e in at if key in e.extra]))
        counts = [sum(1 for e in at if e.base == b) for b in bases]
        out["homogeneity"].append(homogeneity(counts))
        for b, c in zip(bases, counts):
            out[f"share_{b}"].append(c / len(at) if at else math.nan)
    return out


LATE_EPISODES = (26, 50)
"""Episodes over which a run's late reward rate is taken (the second half of §8.6.1's 50)."""
FIRST_EPISODES = 10
"""The first deliveries of a robot in which issue 19 asks how often it found the best base
(§8.6.1: "more difficult and unlikely to reach")."""
LATE_TIME_EPISODES = (25, 30)
"""Episodes over which a run's late time per episode is taken: §7.4's pushes 25-30, where
issue 17 compares learned with manual skills."""


def best_after_first(eps: Sequence[Episode], best: str) -> tuple[int, int]:
    """(deliveries to `best` after the robot's first one there, deliveries after it) of one
    robot's episodes: whether a robot that found the best base stays with it."""
    seq = [e.base for e in sorted(eps, key=lambda e: e.index)]
    if best not in seq:
        return 0, 0
    later = seq[seq.index(best) + 1:]
    return sum(b == best for b in later), len(later)


def run_totals(eps: Sequence[Episode], bases: Sequence[str], robots: Sequence[str],
               sim_seconds: float, values: dict[str, float] | None = None) -> dict[str, float]:
    """Scalar metrics of one run: deliveries, reward per robot-second, base shares, G(X); with
    the base values also the share of the best base after each robot's first visit there
    (the robots' mean, robots that never reached it left out), the share of the best base among
    each robot's first ten deliveries (the robots' mean), and the reward per robot-second over
    episodes 26-50 (each robot's reward over its time in them, averaged); the mean time of
    episodes 25-30 (nan if no robot got there)."""
    counts = [sum(1 for e in eps if e.base == b) for b in bases]
    total = sum(counts)
    out = {
        "deliveries": float(total),
        "reward": float(sum(e.reward for e in eps)),
        "reward_per_s": (sum(e.reward for e in eps) / (sim_seconds * len(robots))
                         if sim_seconds > 0 and robots else 0.0),
        "mean_episode_time": _mean([e.duration for e in eps]),
        "late_episode_time": _mean([e.duration for e in eps
                                    if LATE_TIME_EPISODES[0] <= e.index <= LATE_TIME_EPISODES[1]]),
        "homogeneity": homogeneity(counts),
        "drops": float(sum(e.drops for e in eps)),
    }
    for b, c in zip(bases, counts):
        out[f"share_{b}"] = c / total if total else math.nan
    if values:
        best = max(values, key=values.get)
        shares, late, early = [], [], []
        lo, hi = LATE_EPISODES
        for r in robots:
            mine = [e for e in eps if e.robot == r]
            hit, n = best_after_first(mine, best)
            if n:
                shares.append(hit / n)
            first = [e for e in mine if e.index <= FIRST_EPISODES]
            if first:
                early.append(sum(e.base == best for e in first) / len(first))
            window = [e for e in mine if lo <= e.index <= hi]
            span = sum(e.duration for e in window)
            if window and span > 0:
                late.append(sum(e.reward for e in window) / span)
        out["best_after_first"] = _mean(shares)
        out["best_first_ten"] = _mean(early)
        out["late_reward_per_s"] = _mean(late)
    return out


def _mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else math.nan


PURE_REGION = 0.9
"""A region "separates" holding from not when at least this share of its experience is one of them."""


def holding_dimension(drive: str, held_at_zero: bool) -> int | None:
    """The observation's d_q, which is 0 exactly while the robot holds an object: Eq. 7.3's
    (the push drive) with `held_observation = "zero"`, §8.6's (every other drive) always; None
    where holding is not in the observation."""
    if drive == "push":
        return 2 if held_at_zero else None
    return 0


def holding_separation(observations: np.ndarray, labels: np.ndarray, dim: int,
                       purity: float = PURE_REGION) -> float:
    """Share of the experience (rows of `observations`, their regions `labels`) that lies in
    regions at least `purity` holding (observation[dim] == 0) or at least `purity` not; nan for
    an empty experience."""
    obs = np.asarray(observations, dtype=float)
    labels = np.asarray(labels)
    if len(labels) == 0:
        return math.nan
    holding = obs[: len(labels), dim] == 0.0
    _, inverse, counts = np.unique(labels, return_inverse=True, return_counts=True)
    share = np.bincount(inverse, weights=holding) / counts
    pure = (share >= purity - 1e-9) | (share <= 1.0 - purity + 1e-9)
    return float(counts[pure].sum() / len(labels))
