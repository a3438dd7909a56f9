"""The experience stream of one strategy, Eq. 5.1, organised in episodes (Fig. 8.9).

A *row* is one observation o of I_s together with what happened after it: the action symbol a
started there, its duration d, the reward split (r, rho) and the failure flag f. The successor
observation of row k is row k + 1 of the same episode, so an interaction of Eq. 8.30,
(o_k, a_k, d_k, mu_k, f_k, o_{k+1}), is a pair of consecutive rows. The last row of an episode has
no action yet (`NO_ACTION`): it is the pending observation of the robot's open episode, or the
final observation of a closed one. Hence the invariant: `action[k] >= 0` exactly when row k + 1
exists in the same episode, and transitions never cross an episode boundary.

Rows have stable integer ids, increasing in insertion order, so regions (abstraction.py) and
statistics (smdp.py) can refer to them. Episodes are contiguous runs of ids with a source tag
("own", or the demonstrator's id for imported episodes, §8.5). The experience horizon theta_M
(§5.5.5) drops the oldest rows; as rows only ever leave at the old end, a successor outlives its
predecessor and no transition is left half-known.

Departures and choices:
- Rewards are stored as the split (r, rho) that the motivation layer already computed with
  Eq. 5.11, not as mu: theta_R belongs to the motivation layer, and imitation (Eq. 8.29) hands in
  reconstructed rewards in the same form. rho is a rate (per second); r is received once.
- theta_M counts rows (observations), pending and final ones included.
- Beyond the thesis: a row may be *masked*, an action recorded as tried and failed that the robot
  could not start (`skill.unperceived = "evidence"`, robot/learning.py). It counts as every other
  row, except that P_f's failure rate (Strategy.act) reads only the executed rows.
- Storage is a set of numpy arrays used as a queue: appends are amortised O(1) (doubling, or
  shifting the live rows down once half the buffer is dead), drops are O(1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm.strategy.config import StrategyError

NO_ACTION = -1
OWN = "own"


@dataclass(frozen=True)
class Interaction:
    """One row: observation o, action a, duration d, rewards (r, rho), failure f (Eq. 5.1)."""

    id: int
    episode: int
    observation: np.ndarray
    action: int
    duration: float
    reward: float
    reward_rate: float
    failed: bool

    @property
    def successor(self) -> int | None:
        """Id of the row the action led to (same episode), None for a pending/final row."""
        return self.id + 1 if self.action >= 0 else None


@dataclass(frozen=True)
class Episode:
    """A contiguous run of rows [first, last] from one source ("own" or a demonstrator id)."""

    id: int
    source: str
    first: int
    last: int


class Experience:
    """Rows of Eq. 5.1 in episodes, with stable ids and an optional horizon theta_M (§5.5.5)."""

    def __init__(self, obs_dim: int, horizon: int | None = None, capacity: int = 256) -> None:
        self.obs_dim = int(obs_dim)
        self.horizon = horizon
        self._alloc(max(8, capacity))
        self._lo = self._hi = 0
        self._base = 0  # id of physical row 0
        self._episodes: dict[int, list] = {}  # id -> [source, first, last]; insertion ordered
        self._next_episode = 0
        self._open: int | None = None  # the episode rows are appended to

    def _alloc(self, cap: int) -> None:
        self._obs = np.zeros((cap, self.obs_dim))
        self._act = np.full(cap, NO_ACTION, dtype=np.int64)
        self._dur = np.zeros(cap)
        self._r = np.zeros(cap)
        self._rho = np.zeros(cap)
        self._fail = np.zeros(cap, dtype=bool)
        self._masked = np.zeros(cap, dtype=bool)
        self._ep = np.zeros(cap, dtype=np.int64)

    # -- size and ids -------------------------------------------------------------------------
    def __len__(self) -> int:
        return self._hi - self._lo

    @property
    def first_id(self) -> int:
        """Id of the oldest row still held."""
        return self._base + self._lo

    @property
    def next_id(self) -> int:
        """Id the next appended row will get; live ids are [first_id, next_id)."""
        return self._base + self._hi

    @property
    def last_id(self) -> int | None:
        """Id of the newest row, None when empty."""
        return self.next_id - 1 if len(self) else None

    @property
    def open_episode(self) -> int | None:
        """The episode new rows go to (the robot's own stream), None if closed."""
        return self._open

    def ids(self) -> np.ndarray:
        """All live ids, oldest first."""
        return np.arange(self.first_id, self.next_id)

    def _rows(self, ids: np.ndarray | int) -> np.ndarray | int:
        rows = np.asarray(ids) - self._base
        if rows.size and (rows.min() < self._lo or rows.max() >= self._hi):
            raise StrategyError(f"interaction id outside [{self.first_id}, {self.next_id})")
        return rows

    # -- writing ------------------------------------------------------------------------------
    def begin_episode(self, source: str = OWN) -> int:
        """Close the open episode and open a new (empty) one from `source`."""
        self.close_episode()
        eid = self._next_episode
        self._next_episode += 1
        self._episodes[eid] = [str(source), self.next_id, self.next_id - 1]
        self._open = eid
        return eid

    def close_episode(self) -> None:
        """Close the open episode: its last row stays final (no action). Empty ones vanish."""
        if self._open is not None and self._episodes[self._open][2] < self._episodes[self._open][1]:
            del self._episodes[self._open]
        self._open = None

    def append(self, observation: np.ndarray) -> int:
        """Start the open episode with its first observation; returns the row id."""
        if self._open is None:
            self.begin_episode(OWN)
        ep = self._episodes[self._open]
        if ep[2] >= ep[1]:
            raise StrategyError("episode already has a pending observation; use record()")
        return self._push(observation)

    def record(self, action: int, duration: float, reward: float, reward_rate: float,
               failed: bool, observation: np.ndarray, masked: bool = False) -> tuple[int, int]:
        """Fill the pending row's outcome and append the observation it led to (`masked`: the
        action was not executed, only recorded as failed; module docstring).

        Returns (id of the completed row, id of the new pending row)."""
        if self._open is None or self._episodes[self._open][2] < self._episodes[self._open][1]:
            raise StrategyError("no pending observation to record an action from; append() first")
        if action < 0:
            raise StrategyError(f"action {action} is not an action symbol")
        k = self._hi - 1
        self._act[k], self._dur[k] = action, duration
        self._r[k], self._rho[k], self._fail[k] = reward, reward_rate, failed
        self._masked[k] = masked
        return self._base + k, self._push(observation)

    def add_episode(self, observations: np.ndarray, actions: np.ndarray, durations: np.ndarray,
                    rewards: np.ndarray, reward_rates: np.ndarray, failures: np.ndarray,
                    source: str) -> tuple[int, np.ndarray]:
        """Append a closed episode of m interactions and m + 1 observations (Eq. 8.30).

        The open episode is closed first (Fig. 8.9); the caller reopens its own stream.
        Returns (episode id, row ids)."""
        obs = np.asarray(observations, dtype=float).reshape(-1, self.obs_dim)
        m = len(obs) - 1
        cols = [np.asarray(c).reshape(-1) for c in (actions, durations, rewards, reward_rates, failures)]
        if m < 0 or any(len(c) != m for c in cols):
            raise StrategyError(f"an episode of {len(obs)} observations needs {max(m, 0)} actions, "
                                f"durations, rewards, reward rates and failures")
        if m and cols[0].min() < 0:
            raise StrategyError("imported actions must be action symbols (>= 0)")
        eid = self.begin_episode(source)
        first = self.next_id
        for i in range(len(obs)):
            self._push(obs[i])
        rows = np.arange(first, self.next_id) - self._base
        self._act[rows[:-1]] = cols[0]
        self._dur[rows[:-1]], self._r[rows[:-1]], self._rho[rows[:-1]] = cols[1], cols[2], cols[3]
        self._fail[rows[:-1]] = cols[4].astype(bool)
        self.close_episode()
        return eid, rows + self._base

    def _push(self, observation: np.ndarray) -> int:
        if self._hi == len(self._act):
            self._grow()
        k = self._hi
        self._obs[k] = observation
        self._act[k], self._dur[k], self._r[k], self._rho[k], self._fail[k] = NO_ACTION, 0, 0, 0, False
        self._masked[k] = False
        self._ep[k] = self._open
        self._hi += 1
        self._episodes[self._open][2] = self._base + k
        return self._base + k

    def _grow(self) -> None:
        n, cap = len(self), len(self._act)
        old = (self._obs, self._act, self._dur, self._r, self._rho, self._fail, self._masked, self._ep)
        if self._lo < cap // 2:
            self._alloc(2 * cap)
        new = (self._obs, self._act, self._dur, self._r, self._rho, self._fail, self._masked, self._ep)
        for o, w in zip(old, new):
            w[:n] = o[self._lo:self._hi]
        self._base += self._lo
        self._lo, self._hi = 0, n

    # -- horizon ------------------------------------------------------------------------------
    def drop_oldest(self) -> Interaction:
        """Remove the oldest row and return it (its successor, if any, is still held)."""
        if not len(self):
            raise StrategyError("experience is empty")
        row = self.get(self.first_id)
        self._lo += 1
        ep = self._episodes[row.episode]
        ep[1] += 1
        if ep[1] > ep[2] and row.episode != self._open:
            del self._episodes[row.episode]
        return row

    def over_horizon(self) -> int:
        """How many rows exceed theta_M (0 when unbounded)."""
        return 0 if self.horizon is None else max(0, len(self) - self.horizon)

    # -- reading ------------------------------------------------------------------------------
    def get(self, id_: int) -> Interaction:
        """The row with this id."""
        k = int(self._rows(id_))
        return Interaction(int(id_), int(self._ep[k]), self._obs[k].copy(), int(self._act[k]),
                           float(self._dur[k]), float(self._r[k]), float(self._rho[k]),
                           bool(self._fail[k]))

    def observations(self, ids: np.ndarray) -> np.ndarray:
        """Observations o of these rows, shape (len(ids), obs_dim)."""
        return self._obs[self._rows(ids)]

    def actions(self, ids: np.ndarray) -> np.ndarray:
        """Action symbols of these rows (NO_ACTION for pending/final rows)."""
        return self._act[self._rows(ids)]

    def outcomes(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(durations, rewards r, reward rates rho, failures) of these rows."""
        k = self._rows(ids)
        return self._dur[k], self._r[k], self._rho[k], self._fail[k]

    def masked(self, ids: np.ndarray) -> np.ndarray:
        """Whether these rows were recorded without being executed (module docstring)."""
        return self._masked[self._rows(ids)]

    def episode_of(self, ids: np.ndarray) -> np.ndarray:
        """Episode id of these rows."""
        return self._ep[self._rows(ids)]

    def predecessors(self, ids: np.ndarray) -> np.ndarray:
        """For each id, the id of the row whose action led to it, or -1 (episode start/dropped)."""
        ids = np.asarray(ids, dtype=np.int64)
        prev = ids - 1
        ok = prev >= self.first_id
        out = np.full(len(ids), -1, dtype=np.int64)
        k = prev[ok] - self._base
        out[np.flatnonzero(ok)[self._act[k] >= 0]] = prev[ok][self._act[k] >= 0]
        return out

    def episodes(self) -> list[Episode]:
        """Episodes still (partly) held, oldest first."""
        return [Episode(e, s, f, last) for e, (s, f, last) in self._episodes.items() if last >= f]

    @property
    def n_episodes(self) -> int:
        """len(episodes()) without building them (a robot's status asks every second). Only the
        open episode can be held empty: a closed one is deleted when it empties (`close_episode`,
        `drop_oldest`)."""
        n = len(self._episodes)
        if self._open is not None:
            _, first, last = self._episodes[self._open]
            n -= last < first
        return n

    # -- checkpoint ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain lists and numbers (no pickle)."""
        sl = slice(self._lo, self._hi)
        return {
            "obs_dim": self.obs_dim, "horizon": self.horizon, "first_id": self.first_id,
            "observations": self._obs[sl].tolist(), "actions": self._act[sl].tolist(),
            "durations": self._dur[sl].tolist(), "rewards": self._r[sl].tolist(),
            "reward_rates": self._rho[sl].tolist(), "failures": self._fail[sl].tolist(),
            "episode_of": self._ep[sl].tolist(),
            **({"masked": self._masked[sl].tolist()} if self._masked[sl].any() else {}),
            "episodes": [[e, s, f, last] for e, (s, f, last) in self._episodes.items()],
            "next_episode": self._next_episode, "open": self._open,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Experience:
        """The experience of `to_dict`."""
        n = len(data["actions"])
        exp = cls(data["obs_dim"], data["horizon"], capacity=max(8, 2 * n))
        exp._base, exp._lo, exp._hi = int(data["first_id"]), 0, n
        if n:
            exp._obs[:n] = np.asarray(data["observations"], dtype=float).reshape(n, exp.obs_dim)
        exp._act[:n] = data["actions"]
        exp._dur[:n], exp._r[:n], exp._rho[:n] = data["durations"], data["rewards"], data["reward_rates"]
        exp._fail[:n], exp._ep[:n] = data["failures"], data["episode_of"]
        if "masked" in data:
            exp._masked[:n] = data["masked"]
        exp._episodes = {int(e): [s, int(f), int(last)] for e, s, f, last in data["episodes"]}
        exp._next_episode, exp._open = int(data["next_episode"]), data["open"]
        return exp
