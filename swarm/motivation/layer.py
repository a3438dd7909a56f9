"""The motivation layer (Chap. 4): drives -> mu, mu^p, active drive, reward split, well-being.

At each perception the layer updates every drive (Eq. 4.3-4.4, excitation §4.2.1), computes the
prioritisation vector mu^p (Eq. 4.5, scaled by priority, §4.2.2), picks the active drive (the
least satisfied, §5), splits each drive's change into transition reward and reward rate
(Eq. 5.11, §5.3) and derives the well-being the robot shows on its LED (§4.3, §8.5).

Pure: time comes in as an argument (`Perception.t`), nothing is read from a clock or a file. The
state is explicit: `transition(state, features, t)` is a function; `step` and `perceive` keep the
current state in the object for convenience, and `restore` puts a checkpointed one back.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from swarm.motivation.config import THRESHOLD_REWARD
from swarm.motivation.drives import Drive
from swarm.motivation.priority import active_drive, prioritisation
from swarm.motivation.reward import split_reward
from swarm.motivation.state import MotivationState
from swarm.motivation.wellbeing import wellbeing
from swarm.protocol import Perception


class MotivationLayer:
    """Drives with thresholds and priorities, and the reward threshold theta_R of Eq. 5.11."""

    def __init__(self, drives: Sequence[Drive], threshold_reward: float = THRESHOLD_REWARD,
                 state: MotivationState | None = None):
        self._drives = tuple(drives)
        if not self._drives:
            raise ValueError("a motivation layer needs at least one drive")
        if not all(isinstance(d, Drive) for d in self._drives):
            raise TypeError("drives must be Drive instances")
        names = [d.name for d in self._drives]
        if len(set(names)) != len(names):
            raise ValueError(f"drive names must be unique, got {names}")
        if isinstance(threshold_reward, bool) or not isinstance(threshold_reward, int | float) \
                or not math.isfinite(threshold_reward) or threshold_reward <= 0.0:
            raise ValueError(f"threshold_reward must be a finite number > 0, got {threshold_reward!r}")
        self._threshold_reward = float(threshold_reward)
        self._thresholds = np.array([d.threshold for d in self._drives], dtype=float)
        self._priorities = np.array([d.priority for d in self._drives], dtype=float)
        self._excitation = np.array([d.excitation for d in self._drives], dtype=float)
        self._state = self.initial_state()
        if state is not None:
            self.restore(state)

    @property
    def drives(self) -> tuple[Drive, ...]:
        """The drives, in order of precedence on ties."""
        return self._drives

    @property
    def names(self) -> tuple[str, ...]:
        """Drive names, in order."""
        return tuple(d.name for d in self._drives)

    @property
    def threshold_reward(self) -> float:
        """theta_R of Eq. 5.11, per simulated second."""
        return self._threshold_reward

    @property
    def state(self) -> MotivationState:
        """The state after the last perception (the initial state before the first)."""
        return self._state

    def initial_state(self) -> MotivationState:
        """The state before the first perception: each drive's initial mu, no reward yet."""
        mu = np.array([d.initial for d in self._drives], dtype=float)
        return self._state_of(None, mu, np.zeros_like(mu), np.zeros_like(mu),
                              tuple(d.initial_memory() for d in self._drives))

    def restore(self, state: MotivationState) -> None:
        """Continue from a checkpointed state of a layer with the same drives."""
        if tuple(state.names) != self.names:
            raise ValueError(f"state is of drives {list(state.names)}, this layer has "
                             f"{list(self.names)}")
        self._state = state

    def features(self, p: Perception, robot_id: str) -> tuple[Any, ...]:
        """I_m: each drive's features of robot `robot_id`'s perception, in drive order."""
        return tuple(d.features(p, robot_id) for d in self._drives)

    def transition(self, state: MotivationState, features: Sequence[Any],
                   t: float) -> MotivationState:
        """The state after a perception at time `t` with these per-drive features (pure)."""
        if len(features) != len(self._drives):
            raise ValueError(f"got features for {len(features)} drives, the layer has "
                             f"{len(self._drives)}")
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t!r}")
        mu_prev = np.array(state.mu, dtype=float)
        values = [d.value(f, t, state.t, m, mem)
                  for d, f, m, mem in zip(self._drives, features, mu_prev, state.memory)]
        mu = np.array([v for v, _ in values], dtype=float)
        dt = 0.0 if state.t is None else t - state.t
        r, rho = split_reward(mu_prev, mu, dt, self._threshold_reward, self._excitation)
        return self._state_of(float(t), mu, r, rho, tuple(m for _, m in values))

    def step(self, features: Sequence[Any], t: float) -> MotivationState:
        """Advance the layer's own state by one perception (features given) and return it."""
        self._state = self.transition(self._state, features, t)
        return self._state

    def perceive(self, p: Perception, robot_id: str) -> MotivationState:
        """Preprocess robot `robot_id`'s perception and advance by one step at `p.t`."""
        return self.step(self.features(p, robot_id), p.t)

    def _state_of(self, t: float | None, mu: np.ndarray, r: np.ndarray, rho: np.ndarray,
                  memory: tuple) -> MotivationState:
        mu_p = prioritisation(mu, self._thresholds, self._priorities)
        return MotivationState(
            names=self.names, t=t, mu=tuple(float(x) for x in mu),
            mu_p=tuple(float(x) for x in mu_p), active=active_drive(mu_p),
            r=tuple(float(x) for x in r), rho=tuple(float(x) for x in rho),
            wellbeing=wellbeing(mu_p), memory=memory)
