"""The learned model of one strategy: experience, abstraction, SMDP statistics and values, kept
consistent through every change (§5.4-5.5, Fig. 5.2).

`RegionModel` is the one place that knows how the parts depend on each other:
- a new observation is labelled by xi (nearest neighbour) and stored; the interaction it ends
  is counted in the SMDP statistics and its source region queued for sweeping;
- the experience horizon (§5.5.5) drops the oldest row: its transition leaves the statistics,
  its observation the abstraction, and a region left without observations disappears — this
  touches at most two regions, as §5.5.5 says;
- split and merge (§5.5) relabel observations, then the statistics of exactly the affected
  regions are rebuilt from the experience of their rows (and of the rows leading into them), new
  regions inherit the value of the region(s) they came from, and they and their predecessors
  are queued for sweeping.

Heuristics (heuristics.py) read this object and propose splits and merges; they never change it
themselves.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm.strategy.abstraction import Abstraction
from swarm.strategy.config import StrategyConfig
from swarm.strategy.experience import NO_ACTION, OWN, Experience
from swarm.strategy.smdp import SmdpModel
from swarm.strategy.sweeping import PrioritizedSweeping


class RegionModel:
    """Experience + abstraction xi + SMDP statistics + values of one strategy."""

    def __init__(self, obs_dim: int, n_actions: int, config: StrategyConfig) -> None:
        self.config = config
        self.experience = Experience(obs_dim, config.horizon)
        self.abstraction = Abstraction(obs_dim, config.observation_scale, config.tree_buffer,
                                       config.tree_dead_fraction)
        self.smdp = SmdpModel(config.beta, config.reward_estimate)
        self.sweeping = PrioritizedSweeping(self.smdp, n_actions, config.initial_q,
                                            config.sweep_tolerance, config.tie_tolerance,
                                            config.untried_q)
        self.splits = 0
        self.merges = 0

    @property
    def n_actions(self) -> int:
        return self.sweeping.n_actions

    # -- recording ----------------------------------------------------------------------------
    def start(self, observation: np.ndarray, source: str = OWN) -> int:
        """Open a new episode at this observation; returns its region xi(o)."""
        self.experience.begin_episode(source)
        id_ = self.experience.append(observation)
        region = self._insert(id_, observation)
        self.enforce_horizon()
        return region

    def record(self, action: int, duration: float, reward: float, reward_rate: float,
               failed: bool, observation: np.ndarray, masked: bool = False) -> tuple[int, int]:
        """The pending observation's action ended in `observation`: store and count it
        (`masked`: recorded without being executed, experience.py).

        Returns (s, s'), the regions of the transition."""
        src, dst = self.experience.record(action, duration, reward, reward_rate, failed,
                                          observation, masked)
        s = self.abstraction.region_of(src)
        s2 = self._insert(dst, observation)
        self.smdp.add(s, action, s2, duration, reward, reward_rate, failed)
        self.sweeping.touch([s])
        self.enforce_horizon()
        return s, s2

    def add_episode(self, observations: np.ndarray, actions: np.ndarray, durations: np.ndarray,
                    rewards: np.ndarray, reward_rates: np.ndarray, failures: np.ndarray,
                    source: str) -> np.ndarray:
        """Store a closed episode (imported, Fig. 8.9) and count its transitions; returns its ids."""
        _, ids = self.experience.add_episode(observations, actions, durations, rewards,
                                               reward_rates, failures, source)
        obs = self.experience.observations(ids)
        for id_, o in zip(ids.tolist(), obs):
            self._insert(id_, o)
        self._count(ids[:-1])
        self.sweeping.touch(set(self.abstraction.regions_of(ids[:-1]).tolist()))
        self.enforce_horizon()
        return ids

    def _insert(self, id_: int, observation: np.ndarray) -> int:
        region = self.abstraction.insert(id_, observation)
        if region not in self.sweeping.values:
            self.sweeping.add_region(region)
        return region

    def enforce_horizon(self) -> None:
        """Drop the oldest rows beyond theta_M (§5.5.5)."""
        while self.experience.over_horizon():
            row = self.experience.drop_oldest()
            s = self.abstraction.region_of(row.id)
            if row.action != NO_ACTION:
                s2 = self.abstraction.region_of(row.id + 1)
                self.smdp.remove(s, row.action, s2, row.duration, row.reward, row.reward_rate,
                                 row.failed)
            self.abstraction.delete(row.id)
            if self.abstraction.has_region(s):
                self.sweeping.touch([s])
            else:
                self.sweeping.remove_region(s)

    def sweep(self) -> int:
        """Prioritized sweeping with this step's budget of backups."""
        return self.sweeping.sweep(self.config.max_backups)

    # -- reading ------------------------------------------------------------------------------
    def region(self, observation: np.ndarray) -> int | None:
        """xi(o), None while nothing is stored."""
        return self.abstraction.query(observation) if len(self.abstraction) else None

    def traces(self, region: int, action: int | None = None) -> np.ndarray:
        """Ids of the rows of `region` that start a transition (with `action`, if given)."""
        ids = self.abstraction.members(region)
        acts = self.experience.actions(ids)
        return ids[acts >= 0] if action is None else ids[acts == action]

    def transitions(self, ids: np.ndarray) -> tuple[np.ndarray, ...]:
        """(s, a, s', d, r, rho, f) of the transitions starting at these rows."""
        ids = np.asarray(ids, dtype=np.int64)
        ids = ids[self.experience.actions(ids) >= 0]
        d, r, rho, f = self.experience.outcomes(ids)
        return (self.abstraction.regions_of(ids), self.experience.actions(ids),
                self.abstraction.regions_of(ids + 1), d, r, rho, f)

    def executed_failure_rate(self, region: int, action: int) -> float:
        """f of `action` in `region` over the executed traces only (masked rows left out,
        experience.py); 0 if it was never executed there."""
        ids = self.traces(region, action)
        executed = ~self.experience.masked(ids)
        if not executed.any():
            return 0.0
        return float(self.experience.outcomes(ids[executed])[3].mean())

    def _count(self, ids: np.ndarray) -> None:
        self.smdp.add_many(*self.transitions(ids))

    # -- structure ----------------------------------------------------------------------------
    def split(self, region: int, groups: Sequence[np.ndarray]) -> list[int]:
        """split(s, l_1..l_n) (§5.5) with statistics and values carried over."""
        members = self.abstraction.members(region)
        value = self.sweeping.value(region)
        new = self.abstraction.split(region, groups)
        self._rebuild([region], members, {r: value for r in new})
        self.splits += 1
        return new

    def merge(self, regions: Sequence[int]) -> int:
        """merge(l_1..l_n) (§5.5); the new region starts at the size-weighted mean value."""
        regions = sorted(set(regions))
        sizes = np.array([self.abstraction.size(r) for r in regions], dtype=float)
        vals = np.array([self.sweeping.value(r) for r in regions])
        members = np.concatenate([self.abstraction.members(r) for r in regions])
        new = self.abstraction.merge(regions)
        self._rebuild(regions, members, {new: float(sizes @ vals / sizes.sum())})
        self.merges += 1
        return new

    def _rebuild(self, old: Sequence[int], members: np.ndarray, values: dict[int, float]) -> None:
        touched = self.smdp.drop_regions(old)
        preds = self.experience.predecessors(members)
        rows = np.union1d(members, preds[preds >= 0])
        self._count(rows)
        for r in old:
            self.sweeping.remove_region(r)
        for r, v in values.items():
            self.sweeping.values[r] = v
        around = {p for r in values for p, _ in self.smdp.predecessors(r)}
        self.sweeping.touch(sorted(set(values) | touched | around))
