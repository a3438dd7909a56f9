"""The strategy of ONE motivation (§5, Fig. 5.2): the facade the robot talks to.

The robot keeps one `Strategy` per motivation mu_i (§5: "one strategy for each motivation") and
asks the active one for an action. Protocol, per triggered sample (§5.6):

    region = strategy.observe(o)                       # episode start: no action yet
    a = strategy.act(o, rng)                           # P_f exploration around pi(xi(o))
    ... the skill layer runs a (or another action) for d seconds ...
    strategy.observe(o2, (r, rho), d, failed, action=a_done, rng=rng)
    a = strategy.act(o2, rng)

`observe` takes the *new* observation and the outcome of the action that led to it, so one call
is one interaction (o, a, d, (r, rho), f, o') of Eq. 8.30 and the reward of reaching a goal is
counted at once. The executed action is handed in, not remembered from `act`, because the skill
layer may run another one (exploration mode, §6.1). Every step:
1. the interaction is stored and counted (model.py), the horizon applied (§5.5.5);
2. the heuristics look at the region the action started in and may split or merge it (§5.5);
3. prioritized sweeping spends its budget of backups (Eq. 5.15, sweeping.py).

Imported episodes (imitation, Fig. 8.9) go in with `import_episode`: the robot's own episode is
closed, the import stored as an episode of its own, and the next own interaction continues from
the robot's last observation in a new own episode ("backs up its current state and restores it
again"), so no transition joins two actors.

Rewards come as the split (r, rho) of Eq. 5.11, computed by the motivation layer.
`to_dict`/`from_dict` checkpoint everything as plain lists and numbers, versioned, no pickle;
the SMDP statistics are recomputed from the experience on restore.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from swarm.strategy.config import StrategyConfig, StrategyError
from swarm.strategy.connected import outcome_classes, split_groups, supported_groups
from swarm.strategy.experience import Experience
from swarm.strategy.exploration import choose_action, choose_among, decayed_epsilon, greedy_probability
from swarm.strategy.failure_heuristic import FailureHeuristic
from swarm.strategy.heuristics import Heuristic, Merge, Proposal, Split, make_heuristics
from swarm.strategy.model import RegionModel

FORMAT = "swarm.strategy"
VERSION = 1

log = logging.getLogger(__name__)


class Strategy:
    """Experience, adaptive regions, SMDP and policy for one motivation (§5)."""

    def __init__(self, obs_dim: int, n_actions: int, config: StrategyConfig | None = None,
                 heuristics: Sequence[Heuristic] | None = None) -> None:
        if obs_dim < 1 or n_actions < 0:
            raise StrategyError(f"need obs_dim >= 1 and n_actions >= 0, got {obs_dim}, {n_actions}")
        self.config = config or StrategyConfig()
        if self.config.observation_scale is not None and len(self.config.observation_scale) != obs_dim:
            raise StrategyError(f"strategy.observation_scale has {len(self.config.observation_scale)} "
                                f"entries; the observation has {obs_dim}")
        self.obs_dim = int(obs_dim)
        self.model = RegionModel(obs_dim, n_actions, self.config)
        self.heuristics: list[Heuristic] = (make_heuristics(self.config) if heuristics is None
                                            else list(heuristics))
        self._failure = next((h for h in self.heuristics if isinstance(h, FailureHeuristic)), None)
        """The failure heuristic, also asked about the executed action (`split_actions`)."""
        self._pending: np.ndarray | None = None  # the robot's last own observation
        self._cache: tuple[np.ndarray, int] | None = None  # (observation, region) for act()
        self._acts = 0
        self._explored = 0
        self._explore_p = float(self.config.epsilon)
        self.last_change: str | None = None
        self.rejected = 0
        """Split proposals that the observations did not support (`supported_groups`)."""
        self._masked_seen = False
        """Whether a masked row was recorded (then P_f reads the executed traces only)."""

    @property
    def n_actions(self) -> int:
        return self.model.n_actions

    @property
    def n_regions(self) -> int:
        return self.model.abstraction.n_regions

    def add_actions(self, count: int = 1) -> None:
        """The skill layer announced `count` new skills (§6): the action set grows."""
        self.model.sweeping.n_actions += int(count)
        self.model.sweeping.touch_all()

    # -- experience ---------------------------------------------------------------------------
    def observe(self, observation: np.ndarray, reward_split: tuple[float, float] = (0.0, 0.0),
                duration: float = 0.0, failed: bool = False, action: int | None = None,
                rng: np.random.Generator | None = None, masked: bool = False) -> int:
        """Record one interaction ending in `observation` (Eq. 5.1); returns xi(observation).

        With `action=None` a new own episode starts at `observation` (the other arguments are
        ignored); otherwise `action` was executed from the previous observation for `duration`
        seconds, earned the reward split (r, rho) of Eq. 5.11 and `failed` or not. `rng` seeds
        the clustering of the heuristics. `masked`: the action could not start and is recorded
        as tried (`failed`) for the heuristics, but P_f's failure rate (`act`) leaves it out
        (experience.py)."""
        o = self._check_observation(observation)
        if action is None:
            self.model.start(o)
        else:
            a = self._check_action(action)
            r, rho = (float(x) for x in reward_split)
            d = float(duration)
            if not (np.isfinite(r) and np.isfinite(rho) and np.isfinite(d) and d >= 0):
                raise StrategyError(f"reward split {reward_split!r} and duration {duration!r} "
                                    "must be finite, the duration >= 0")
            if self._pending is None:
                raise StrategyError("no episode is open: call observe(o) without an action first")
            if self.model.experience.open_episode is None:  # an import closed our episode
                self.model.start(self._pending)
            s, _ = self.model.record(a, d, r, rho, bool(failed), o, bool(masked))
            self._masked_seen |= bool(masked)
            self._adapt(s, rng, a)
        self.model.sweep()
        self._pending = o
        region = self.model.abstraction.region_of(self.model.experience.last_id)
        self._cache = (o, region)
        return region

    def end_episode(self) -> None:
        """The own episode ended (e.g. goal reached, robot reset): the next observe starts one."""
        self.model.experience.close_episode()
        self._pending = None

    def import_episode(self, observations: np.ndarray, actions: Sequence[int],
                       durations: Sequence[float], reward_splits: Sequence[tuple[float, float]],
                       failures: Sequence[bool] | None = None, source: str = "imitation",
                       rng: np.random.Generator | None = None) -> None:
        """Add an episode of m interactions and m + 1 observations from another robot (Fig. 8.9;
        failures default to False, §8.5). The own stream resumes afterwards."""
        obs = np.asarray(observations, dtype=float).reshape(-1, self.obs_dim)
        acts = np.asarray(actions, dtype=np.int64).reshape(-1)
        rew = np.asarray(reward_splits, dtype=float).reshape(-1, 2)
        fails = np.zeros(len(acts), dtype=bool) if failures is None else np.asarray(failures, bool)
        if not np.all(np.isfinite(obs)) or not np.all(np.isfinite(rew)):
            raise StrategyError("imported observations and rewards must be finite")
        if len(acts) and (acts.min() < 0 or acts.max() >= self.n_actions):
            raise StrategyError(f"imported actions must be in [0, {self.n_actions})")
        if source == "own":
            raise StrategyError("an imported episode needs a source other than 'own'")
        ids = self.model.add_episode(obs, acts, np.asarray(durations, dtype=float), rew[:, 0],
                                     rew[:, 1], fails, source)
        ids = ids[np.isin(ids, self.model.experience.ids())][:-1]  # the horizon may have eaten some
        for s in sorted(set(self.model.abstraction.regions_of(ids).tolist())):
            self._adapt(s, rng)
        self.model.sweep()
        self._cache = None

    def _adapt(self, region: int, rng: np.random.Generator | None,
               executed: int | None = None) -> None:
        """At most one change of `region`: the heuristics in order on its greedy action, then
        (`split_actions = "executed"`) the failure heuristic on the action just executed."""
        if not self.model.abstraction.has_region(region):
            return
        for h in self.heuristics:
            proposal = h.propose(self.model, region, rng)
            if proposal is not None and self._apply(proposal):
                return
        if (executed is None or self.config.split_actions != "executed" or self._failure is None
                or executed == self.model.sweeping.greedy(region)):
            return
        proposal = self._failure.for_action(self.model, region, executed)
        if proposal is not None:
            self._apply(proposal)

    def _apply(self, proposal: Proposal) -> bool:
        if isinstance(proposal, Split):
            ab, c = self.model.abstraction, self.model.config
            scaled = lambda ids: self.model.experience.observations(ids) / ab.scale  # noqa: E731
            region = None
            if c.split_evidence == "region":
                ids = self.model.traces(proposal.region)
                _, r, _, failed = self.model.experience.outcomes(ids)
                region = (ids, self.model.experience.actions(ids), outcome_classes(failed, r))
            groups = supported_groups(proposal.groups, scaled, c.split_depth,
                                      max(2, c.min_split_visits // 2), c.split_alpha,
                                      region=region)
            if len(groups) < 2:
                self.rejected += 1
                return False
            groups = split_groups(groups, scaled, c.split_gap, c.split_extent, c.split_min_part)
            new = self.model.split(proposal.region, groups)
            self.last_change = f"split {proposal.region} -> {new}: {proposal.reason}"
        elif isinstance(proposal, Merge):
            new = self.model.merge(proposal.regions)
            self.last_change = f"merge {list(proposal.regions)} -> {new}: {proposal.reason}"
        else:
            raise StrategyError(f"unknown proposal {proposal!r}")
        log.debug("%s", self.last_change)
        return True

    # -- policy -------------------------------------------------------------------------------
    def region(self, observation: np.ndarray) -> int | None:
        """xi(o) (Eq. 5.21); None before the first observation."""
        o = self._check_observation(observation)
        if self._cache is not None and np.array_equal(self._cache[0], o):
            return self._cache[1]
        return self.model.region(o)

    def greedy_action(self, observation: np.ndarray) -> int:
        """pi(xi(o)), Eq. 5.16 (action 0 before any experience)."""
        s = self.region(observation)
        return 0 if s is None else self.model.sweeping.greedy(s)

    def q_values(self, observation: np.ndarray) -> np.ndarray:
        """Q(xi(o), a) for every action, Eq. 5.15 (initial_q before any experience)."""
        s = self.region(observation)
        return (np.full(self.n_actions, self.config.initial_q) if s is None
                else self.model.sweeping.q_values(s))

    def value(self, observation: np.ndarray) -> float:
        """V(xi(o)), Eq. 5.15."""
        s = self.region(observation)
        return self.config.initial_q if s is None else self.model.sweeping.value(s)

    def act(self, observation: np.ndarray, rng: np.random.Generator,
            available: np.ndarray | None = None) -> int:
        """The action to execute at o: pi(xi(o)) or, with P_f of Fig. 5.4, another one (§5.7).

        Ties in pi (Eq. 5.16) are broken at random with `rng`. `available` (a boolean per
        action, None = all) restricts the choice, greedy and exploratory, to the actions the
        robot can start now; Q and V are not restricted (the values are those of the task, which
        the robot will face once it can). A strategy made before its skills (n_actions = 0,
        §6.1.1's exploration) has nothing to choose yet: StrategyError."""
        if self.n_actions == 0:
            raise StrategyError("no actions yet: the skill layer has announced no skill")
        cand = None
        if available is not None:
            mask = np.asarray(available, dtype=bool).reshape(-1)
            if mask.shape != (self.n_actions,) or not mask.any():
                raise StrategyError(f"available must be {self.n_actions} flags, one of them true")
            cand = None if mask.all() else np.flatnonzero(mask)
        s = self.region(observation)
        self._acts += 1
        if s is None:
            self._explore_p = 1.0
            self._explored += 1
            return int(rng.integers(self.n_actions) if cand is None
                       else cand[rng.integers(len(cand))])
        if cand is None:
            ties = self.model.sweeping.greedy_set(s)
        else:
            q = self.model.sweeping.q_values(s)[cand]
            ties = cand[q >= q.max() - self.config.tie_tolerance]
        greedy = int(ties[0] if len(ties) == 1 else ties[rng.integers(len(ties))])
        f = (self.model.executed_failure_rate(s, greedy) if self._masked_seen
             else self.model.smdp.failure_rate(s, greedy))
        eps = decayed_epsilon(self.config.epsilon, self.model.smdp.n_s(s), self.config.epsilon_visits)
        n_choices = self.n_actions if cand is None else len(cand)
        self._explore_p = 1.0 - greedy_probability(f, eps) if n_choices > 1 else 0.0
        if cand is None:
            action, explored = choose_action(greedy, f, eps, self.n_actions, rng)
        else:
            action, explored = choose_among(greedy, f, eps, cand, rng)
        self._explored += explored
        return action

    def status(self) -> dict[str, float]:
        """Numbers for the robot status: regions, experience, exploration rate, ..."""
        m = self.model
        return {
            "regions": float(m.abstraction.n_regions),
            "experience": float(len(m.experience)),
            "episodes": float(m.experience.n_episodes),
            "transitions": float(m.smdp.n_transitions),
            "exploration_rate": float(self._explore_p),
            "explored_fraction": self._explored / self._acts if self._acts else 0.0,
            "splits": float(m.splits),
            "merges": float(m.merges),
            "rejected_splits": float(self.rejected),
            "sweep_pending": float(m.sweeping.pending),
            "backups": float(m.sweeping.backups),
        }

    # -- checks -------------------------------------------------------------------------------
    def _check_observation(self, observation: np.ndarray) -> np.ndarray:
        o = np.asarray(observation, dtype=float).reshape(-1)
        if o.shape != (self.obs_dim,) or not np.all(np.isfinite(o)):
            raise StrategyError(f"an observation must be {self.obs_dim} finite numbers, got {observation!r}")
        return o.copy()

    def _check_action(self, action: int) -> int:
        a = int(action)
        if a != action or not 0 <= a < self.n_actions:
            raise StrategyError(f"action {action!r} is not in [0, {self.n_actions})")
        return a

    # -- checkpoint ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Everything learned, as plain lists and numbers (versioned; no pickle)."""
        m = self.model
        ids = m.experience.ids()
        return {
            "format": FORMAT, "version": VERSION, "config": self.config.to_dict(),
            "obs_dim": self.obs_dim, "n_actions": self.n_actions,
            "experience": m.experience.to_dict(),
            "labels": m.abstraction.regions_of(ids).tolist() if len(ids) else [],
            "next_region": m.abstraction.next_region,
            "values": [[s, v] for s, v in sorted(m.sweeping.values.items())],
            "queue": [[s, p] for s, p in m.sweeping.queue()],
            "pending": None if self._pending is None else self._pending.tolist(),
            "counters": {"splits": m.splits, "merges": m.merges, "acts": self._acts,
                         "explored": self._explored, "backups": m.sweeping.backups,
                         "rejected": self.rejected},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], heuristics: Sequence[Heuristic] | None = None) -> Strategy:
        """The strategy of `to_dict`; a foreign format or a newer version is a StrategyError."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise StrategyError("not a strategy checkpoint (format is not 'swarm.strategy')")
        if data.get("version") != VERSION:
            raise StrategyError(f"strategy checkpoint version {data.get('version')!r} is not "
                                f"supported; this build reads version {VERSION}")
        st = cls(int(data["obs_dim"]), int(data["n_actions"]),
                 StrategyConfig.from_dict(data["config"]), heuristics)
        m = st.model
        m.experience = Experience.from_dict(data["experience"])
        ids = m.experience.ids()
        if len(ids) != len(data["labels"]):
            raise StrategyError("strategy checkpoint is inconsistent: labels do not match experience")
        m.abstraction.load(ids, m.experience.observations(ids), np.asarray(data["labels"], np.int64),
                           int(data["next_region"]))
        m.smdp.add_many(*m.transitions(ids))
        m.sweeping.restore({int(s): float(v) for s, v in data["values"]},
                           [(int(s), float(p)) for s, p in data["queue"]])
        c = data["counters"]
        m.splits, m.merges, m.sweeping.backups = c["splits"], c["merges"], c["backups"]
        st._acts, st._explored = c["acts"], c["explored"]
        st.rejected = int(c.get("rejected", 0))
        st._masked_seen = bool(len(ids) and m.experience.masked(ids).any())
        if data["pending"] is not None:
            st._pending = np.asarray(data["pending"], dtype=float)
            if m.experience.last_id is not None and m.experience.open_episode is not None:
                st._cache = (st._pending, m.abstraction.region_of(m.experience.last_id))
        return st
