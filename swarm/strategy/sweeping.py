"""Values and greedy policy (Eq. 5.15, 5.16) kept current by prioritized sweeping [128].

Moore & Atkeson's prioritized sweeping: a region whose model changed is queued with its Bellman
error |max_a Q(s, a) - V(s)| as priority; each step pops at most `max_backups` regions, backs
each up with Eq. 5.15, and queues every predecessor (p, a) of a backed-up region s with priority
P(s|p, a) gamma(p, a, s) |Delta V(s)|. Regions whose priority does not exceed `tolerance` are not
queued. The queue is a binary heap with lazy deletion (a region's entry is valid while its
priority equals the recorded one), ties broken by insertion order, so sweeping is deterministic.

Unknown (s, a) pairs — actions never tried in s — have Q = `initial_q` and take part in the max of
Eq. 5.15/5.16; a region with no experience has V = initial_q. The default 0 is *neutral* ("no
reward expected"): it is optimistic when the motivation layer mostly hands out costs (negative
rho), which then makes the greedy policy try every action once, and pessimistic when it hands out
gains, where exploration (P_f, Fig. 5.4) has to find them. Ties in Eq. 5.16 (Q within
`tie_tolerance`) go to the lowest action index; `Strategy.act` draws among tied actions with its
generator instead, so that before any reward has been seen the policy is a random walk rather
than a fixed cycle.

With `untried = "elsewhere"` an action never tried in s takes instead the highest Q that action
has in a region where it was tried, if that is above initial_q (a region with no experience at
all keeps V = initial_q): optimism bounded by what the action has done elsewhere — the role
initial_q = 0 plays under §7's costs (where every Q is below 0, so nothing changes there), kept
under §8's gains. Measured (ctf3, six learners, seed 8, 3,000 s): a robot's "holding" region
split off after its first black delivery had never tried approach black (n = 0, Q = initial_q
= 0) against Q(approach yellow) = 10 after 37 visits; P_f chose black in about 3 % of them,
never did, and the robot delivered to yellow from there 39 times while black was worth 133-195
in its other holding regions. Moore & Atkeson's prioritized sweeping [128] explores by the same
optimism for pairs not yet tried. The priors are refreshed at the end of each `sweep` from the
Q values of the last backups; a prior that moved queues the regions that lack the action.
`untried = "initial"` is the neutral reading above.

Not done: the same prior as k pseudo-transitions for an action tried only a few times (a
shrinkage estimate, (n Q + k prior) / (n + k)). Measured on seed 1 (3,000 s): in a holding
region where approach black had been tried once and timed out (Q = -1, against 305 in another
holding region), approach yellow (Q = 13) stayed greedy for 18 decisions; with k = 1 that case
was gone, but every self-loop (approach object while holding: a 0.1-s failure that leaves Q(s,
a) = gamma V(s)) rose above V(s) towards the prior, and the L-maze and carry tests failed.

`value_iteration` solves the same Bellman equation by full sweeps (Eq. 5.9 with the SMDP model);
it is the reference that prioritized sweeping must converge to.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable

import numpy as np

from swarm.strategy.smdp import SmdpModel

UNTRIED = ("initial", "elsewhere")
"""What Q an action never tried in a region has: initial_q, or its best Q elsewhere."""


class PrioritizedSweeping:
    """V(s) and pi(s) of Eq. 5.15/5.16 over an `SmdpModel`, updated by prioritized sweeping."""

    def __init__(self, model: SmdpModel, n_actions: int, initial_q: float = 0.0,
                 tolerance: float = 1e-6, tie_tolerance: float = 1e-4,
                 untried: str = "initial") -> None:
        if untried not in UNTRIED:
            raise ValueError(f"untried must be one of {UNTRIED}, got {untried!r}")
        self.model = model
        self.n_actions = int(n_actions)
        self.initial_q = float(initial_q)
        self.untried = untried
        self._prior: dict[int, float] = {}
        """Q of an action never tried in a region, per action ("elsewhere"; empty otherwise)."""
        self._tried_q: dict[int, dict[int, float]] = {}
        """Q(s, a) of the tried actions of s at its last backup (the priors' source)."""
        self.tolerance = float(tolerance)
        self.tie_tolerance = float(tie_tolerance)
        self.values: dict[int, float] = {}
        self._heap: list[tuple[float, int, int]] = []
        self._prio: dict[int, float] = {}
        self._tick = 0
        self.backups = 0

    # -- regions ------------------------------------------------------------------------------
    def add_region(self, s: int, value: float | None = None) -> None:
        """Give a new region a value (default initial_q) and queue it."""
        self.values[s] = self.initial_q if value is None else float(value)
        self.touch([s])

    def remove_region(self, s: int) -> None:
        """Forget a region that no longer exists."""
        self.values.pop(s, None)
        self._prio.pop(s, None)
        self._tried_q.pop(s, None)

    def untried_q(self, a: int) -> float:
        """Q(s, a) of an action a never tried in s: initial_q, or ("elsewhere") the highest
        Q(s', a) of a region s' where a was tried if that is higher."""
        return max(self._prior.get(a, self.initial_q), self.initial_q)

    def refresh_priors(self) -> None:
        """Recompute the untried-action priors from the regions' last backed-up Q values and
        queue the regions lacking an action whose prior moved."""
        if self.untried != "elsewhere":
            return
        for s in self.values:
            if s not in self._tried_q:
                self._tried_q[s] = self._tried(s)
        best: dict[int, float] = {}
        for qs in self._tried_q.values():
            for a, q in qs.items():
                if q > best.get(a, -np.inf):
                    best[a] = q
        moved = {a for a in set(best) | set(self._prior)
                 if abs(best.get(a, self.initial_q) - self._prior.get(a, self.initial_q))
                 > self.tolerance}
        self._prior = best
        if moved:
            for s in self.values:
                if any(a not in self._tried_q[s] for a in moved if a < self.n_actions):
                    self._push(s, self.bellman_error(s))

    def _tried(self, s: int) -> dict[int, float]:
        return self.model.tried_q(s, self.values, self.initial_q, self.n_actions)

    def value(self, s: int) -> float:
        """V(s), Eq. 5.15 (initial_q for a region never seen)."""
        return self.values.get(s, self.initial_q)

    # -- Q and policy -------------------------------------------------------------------------
    def q_values(self, s: int) -> np.ndarray:
        """Q(s, a) for every action: the bracket of Eq. 5.15; initial_q where a was never tried."""
        return np.array(self._q_list(s), dtype=float)

    def _q_list(self, s: int) -> list[float]:
        """`q_values` as a list (plain Python: the heuristics ask for pi(s) several times a step)."""
        acts = self.model.actions(s)
        n = self.n_actions
        q = [self.untried_q(a) for a in range(n)] if acts else [self.initial_q] * n
        for a in acts:
            if a < n:
                q[a] = self.model.q_value(s, a, self.values, self.initial_q)
        return q

    def greedy(self, s: int) -> int:
        """pi(s) = argmax_a Q(s, a), Eq. 5.16 (lowest index on ties): the first of `greedy_set`."""
        q = self._q_list(s)
        floor = max(q) - self.tie_tolerance
        return next(a for a, v in enumerate(q) if v >= floor)

    def greedy_set(self, s: int) -> np.ndarray:
        """All actions whose Q(s, a) is within `tie_tolerance` of the maximum, ascending.

        Sweeping leaves values accurate to about tolerance / (1 - gamma), so closer Q values
        are not told apart."""
        q = self.q_values(s)
        return np.flatnonzero(q >= q.max() - self.tie_tolerance)

    def best_q(self, s: int) -> float:
        """max_a Q(s, a), the right-hand side of Eq. 5.15 (plain Python: the hot path)."""
        acts = [a for a in self.model.actions(s) if a < self.n_actions]
        best = -np.inf
        if len(acts) < self.n_actions:
            if self._prior and acts:
                tried = set(acts)
                best = max(self.untried_q(a) for a in range(self.n_actions) if a not in tried)
            else:
                best = self.initial_q
        for a in acts:
            q = self.model.q_value(s, a, self.values, self.initial_q)
            if q > best:
                best = q
        return float(best)

    def bellman_error(self, s: int) -> float:
        """|max_a Q(s, a) - V(s)|."""
        return abs(self.best_q(s) - self.value(s))

    # -- sweeping -----------------------------------------------------------------------------
    def touch(self, regions: Iterable[int]) -> None:
        """The model of these regions changed: queue them by their Bellman error."""
        for s in regions:
            if s in self.values:
                self._push(s, self.bellman_error(s))

    def touch_all(self) -> None:
        """Queue every region (after the action set grew, or a restore)."""
        self.touch(sorted(self.values))

    def _push(self, s: int, priority: float) -> None:
        if priority <= self.tolerance or priority <= self._prio.get(s, -1.0):
            return
        self._prio[s] = priority
        self._tick += 1
        heapq.heappush(self._heap, (-priority, self._tick, s))

    def backup(self, s: int) -> float:
        """V(s) <- max_a Q(s, a) (Eq. 5.15); queue predecessors; returns |Delta V(s)|."""
        if self.untried == "elsewhere":
            tried = self._tried_q[s] = self._tried(s)
            if len(tried) == self.n_actions:  # every action tried: no prior takes part
                new = float(max(tried.values()))
            else:
                missing = [self.untried_q(a) if tried else self.initial_q
                           for a in range(self.n_actions) if a not in tried]
                new = float(max([*tried.values(), *missing], default=self.initial_q))
        else:
            new = self.best_q(s)
        values = self.values
        delta = abs(new - values.get(s, self.initial_q))
        values[s] = new
        self.backups += 1
        if delta > self.tolerance:  # `_push` inlined: the hot path of every sweep
            tol, prio, heap = self.tolerance, self._prio, self._heap
            for p, w in self.model.predecessor_weights(s):
                if p in values:
                    priority = w * delta
                    if priority <= tol or priority <= prio.get(p, -1.0):
                        continue
                    prio[p] = priority
                    self._tick += 1
                    heapq.heappush(heap, (-priority, self._tick, p))
        return delta

    def sweep(self, max_backups: int) -> int:
        """Back up at most `max_backups` regions, highest priority first; returns how many."""
        done = 0
        while self._heap and done < max_backups:
            neg, _, s = heapq.heappop(self._heap)
            if self._prio.get(s) != -neg:
                continue  # stale entry
            del self._prio[s]
            self.backup(s)
            done += 1
        self.refresh_priors()
        if not self._prio:
            self._heap.clear()
        return done

    @property
    def pending(self) -> int:
        """Regions waiting in the queue."""
        return len(self._prio)

    def queue(self) -> list[tuple[int, float]]:
        """(region, priority) of the queued regions, highest priority first (for checkpoints)."""
        return sorted(self._prio.items(), key=lambda kv: (-kv[1], kv[0]))

    def restore(self, values: dict[int, float], queue: Iterable[tuple[int, float]]) -> None:
        """Set values and queue from a checkpoint."""
        self.values = {int(s): float(v) for s, v in values.items()}
        self._heap, self._prio = [], {}
        for s, p in queue:
            self._push(int(s), float(p))


def value_iteration(model: SmdpModel, regions: Iterable[int], n_actions: int,
                    initial_q: float = 0.0, tol: float = 1e-12,
                    max_iter: int = 100_000, untried: str = "initial") -> dict[int, float]:
    """V of Eq. 5.15 by synchronous full sweeps until the largest change is below `tol`
    (`untried` as in `PrioritizedSweeping`)."""
    regions = sorted(regions)
    index = {s: i for i, s in enumerate(regions)}
    m = len(regions)
    rew = np.full((m, n_actions), initial_q)
    known = np.zeros((m, n_actions), dtype=bool)
    weight = np.zeros((m, n_actions, m))
    for s in regions:
        for a in model.actions(s):
            if a >= n_actions:
                continue
            known[index[s], a] = True
            rew[index[s], a] = model.reward_hat(s, a)
            for s2 in model.successors(s, a):
                weight[index[s], a, index[s2]] = model.backup_weight(s, a, s2)
    v = np.full(m, initial_q)
    for _ in range(max_iter):
        q = rew + weight @ v
        if untried == "elsewhere":
            prior = np.where(known, q, -np.inf).max(axis=0)
            prior = np.maximum(np.where(np.isfinite(prior), prior, initial_q), initial_q)
            some = known.any(axis=1, keepdims=True)  # a region with no experience: initial_q
            q = np.where(known, q, np.where(some, prior, initial_q))
        else:
            q = np.where(known, q, initial_q)
        new = q.max(axis=1)
        if np.max(np.abs(new - v), initial=0.0) < tol:
            v = new
            break
        v = new
    return {s: float(v[index[s]]) for s in regions}
