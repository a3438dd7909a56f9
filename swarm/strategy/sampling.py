"""Sample frequency (§5.6): when a perception becomes a new interaction of the experience.

The strategy layer does not decide on every perception. A new action is triggered (and the
interaction since the last trigger is recorded) when at least one holds:

- the observation moved: d(o_t1, o_t2) > theta_o,
- the motivation changed: |mu_t2 - mu_t1| > theta_r,
- time passed: t2 - t1 > theta_t,

where t1 is the last trigger. Choices (the thesis leaves them to the application): d is the
Euclidean distance of the observations after the abstraction's per-dimension scaling, so theta_o
is in the same units as region distances; for a motivation vector |.| is the largest component
change. Times come in as data (Perception.t); the class reads no clock. The first sample
always triggers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from swarm.strategy.config import StrategyConfig


@dataclass
class SampleTrigger:
    """Decides, perception by perception, whether §5.6 triggers a new interaction."""

    theta_o: float
    """Minimum (scaled) observation distance d(o_t1, o_t2) that triggers."""
    theta_r: float
    """Minimum motivation change |mu_t2 - mu_t1| that triggers."""
    theta_t: float
    """Maximum time t2 - t1 without a trigger, seconds."""
    scale: Sequence[float] | None = None
    """Per-dimension unit of the observation (as in the abstraction); None = 1."""
    _o: np.ndarray | None = field(default=None, init=False, repr=False)
    _mu: np.ndarray | None = field(default=None, init=False, repr=False)
    _t: float = field(default=0.0, init=False, repr=False)

    @classmethod
    def from_config(cls, config: StrategyConfig) -> SampleTrigger:
        """A trigger with theta_o, theta_r, theta_t and the observation scale of `config`."""
        return cls(config.theta_o, config.theta_r, config.theta_t, config.observation_scale)

    def check(self, observation: np.ndarray, mu: float | Sequence[float], t: float) -> str | None:
        """Why this sample triggers ("first", "observation", "motivation", "time"), or None.

        A trigger makes (observation, mu, t) the new reference."""
        o = np.asarray(observation, dtype=float).reshape(-1)
        m = np.atleast_1d(np.asarray(mu, dtype=float))
        if self.scale is not None:
            o = o / np.asarray(self.scale, dtype=float)
        reason = None
        if self._o is None or self._o.shape != o.shape or self._mu.shape != m.shape:
            reason = "first"
        elif float(np.linalg.norm(o - self._o)) > self.theta_o:
            reason = "observation"
        elif float(np.max(np.abs(m - self._mu))) > self.theta_r:
            reason = "motivation"
        elif t - self._t > self.theta_t:
            reason = "time"
        if reason is not None:
            self._o, self._mu, self._t = o, m, float(t)
        return reason

    def reset(self) -> None:
        """Forget the reference: the next sample triggers (e.g. at an episode start)."""
        self._o = self._mu = None
