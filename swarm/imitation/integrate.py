"""Integrating recognised behaviour (§8.5, Eq. 8.29, 8.30, Fig. 8.9).

A recognised trace (Eq. 8.28) becomes interactions I = (o, a, d, mu, f, o') of Eq. 5.1:
- d: the time between the start and the end of the recognised transition;
- the motivation: approximated from the demonstrator's LED. Our LED shows -||mu^p|| (see
  `swarm.motivation.wellbeing`), so mu^D = -LED^D; Eq. 8.29 rescales it to the imitator's own
  range, mu_hat = mu^D (mu^I_max - mu^I_min) / (mu^D_max - mu^D_min), and the reward split of
  Eq. 5.11 turns mu_hat's changes into the transition reward r and the reward rate rho, tick by
  tick, with the imitator's own threshold (`swarm.motivation.split_reward`); an interaction sums
  r and averages rho over its ticks, as the learning controller does. One difference: the
  imitator cannot know the demonstrator's excitation, so on a jump tick r is the whole fall
  -Delta mu_hat and rho is 0 (its own layer keeps the known excitation in rho, r = 20 where
  we get 19.99 for a delivery worth 20 at 0.1/s drift);
- f: false (§8.5: "The failure signals f are all assumed to be false").
Whether a trace is worth importing is decided from its approximated rewards (§8.5: "if the
demonstrator did not show any significant change in its overall well-being, it is irrelevant"):
its transition rewards (the significant changes, Eq. 5.11) must sum to at least `min_reward` in
absolute value (ours). A trace with reward rates only (the steady drift every robot has) says
nothing about where rewards are, and is not imported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarm.imitation.recognize import Step
from swarm.motivation import split_reward


@dataclass(frozen=True)
class ImportedEpisode:
    """An episode for `Strategy.import_episode` (Eq. 8.30): m interactions, m + 1 observations."""

    demonstrator: str
    observations: np.ndarray
    actions: tuple[int, ...]
    durations: tuple[float, ...]
    reward_splits: tuple[tuple[float, float], ...]

    @property
    def total_reward(self) -> float:
        """Sum of |r| + |rho| d over the interactions."""
        return float(sum(abs(r) + abs(rho) * d for (r, rho), d in zip(self.reward_splits, self.durations)))

    @property
    def transition_reward(self) -> float:
        """Sum of |r| over the interactions: the significant changes (the usefulness test of §8.5)."""
        return float(sum(abs(r) for r, _ in self.reward_splits))


def approximate_motivation(leds: np.ndarray, own_span: float, demonstrator_span: float) -> np.ndarray:
    """mu_hat of Eq. 8.29 from the observed LED values (mu^D = -LED)."""
    if demonstrator_span <= 0:
        return np.zeros_like(np.asarray(leds, dtype=float))
    return -np.asarray(leds, dtype=float) * (own_span / demonstrator_span)


def tick_rewards(mu_hat: np.ndarray, times: np.ndarray, threshold_reward: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(r_i, rho_i) of Eq. 5.11 for each tick step (i-1, i]; index 0 is zero.

    One `split_reward` call per distinct step length (in lockstep all steps are one control
    period, so one call)."""
    mu_hat, times = np.asarray(mu_hat, dtype=float), np.asarray(times, dtype=float)
    r, rho = np.zeros(len(mu_hat)), np.zeros(len(mu_hat))
    if len(mu_hat) < 2:
        return r, rho
    dt = np.diff(times)
    for step in np.unique(dt):
        at = np.flatnonzero(dt == step)
        ri, rhoi = split_reward(mu_hat[at], mu_hat[at + 1], float(step), threshold_reward)
        r[at + 1], rho[at + 1] = ri, rhoi
    return r, rho


def episode(demonstrator: str, trace: list[Step], observations: np.ndarray, times: np.ndarray,
            r: np.ndarray, rho: np.ndarray) -> ImportedEpisode:
    """The interactions of one recognised trace (Eq. 8.30), rewards summed per transition."""
    obs = [observations[trace[0].start]]
    actions, durations, splits = [], [], []
    for s in trace:
        d = float(times[s.end] - times[s.start])
        dt = np.diff(times[s.start:s.end + 1])
        total_r = float(r[s.start + 1:s.end + 1].sum())
        rate = float((rho[s.start + 1:s.end + 1] * dt).sum() / d) if d > 0 else 0.0
        obs.append(observations[s.end])
        actions.append(s.action)
        durations.append(d)
        splits.append((total_r, rate))
    return ImportedEpisode(demonstrator, np.array(obs, dtype=float), tuple(actions), tuple(durations),
                           tuple(splits))
