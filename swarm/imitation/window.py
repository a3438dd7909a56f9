"""Observation windows (§8.2, Eq. 8.2): what the imitator keeps of each robot it watches.

For every other robot D in view the imitator keeps the last N raw perceptions O^I (its own,
imitator-centric, each with D's perceived pose) and D's LED values. A significant change of the
observed well-being starts an imitation attempt on the stretch before it in which the well-being
moved quasi-monotonically (§8.2). The LED range of every robot, the imitator's own included, is
tracked for the calibration of Eq. 8.29.

Our definitions (the thesis gives none):
- significant change: one step in which D's LED moves faster than `change_rate` per second (a
  jump in the sense of Eq. 5.11, in D's own LED units), after D was watched for
  `calibration_seconds`;
- the stretch: walking back from the change, the steps that keep the direction of the LED's
  trend (against it at most at `monotonic_tolerance` per second), up to the previous significant
  step or the start of the window; it ends with the first observation after the change, so the
  rewarding change is inside it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm.imitation.config import ImitationConfig
from swarm.protocol import Perception, SeenRobot


@dataclass
class Frame:
    """One entry of O^I: the imitator's raw perception and the demonstrator as seen in it, with
    what the imitator derived from it (whatever the window's `derive` returns, when it arrived;
    the imitator leaves it None and fills in D's I_s and I_a the first time a recognition reads
    the frame, so that frames no recognition reads are never transformed, and none twice)."""

    t: float
    perception: Perception
    demonstrator: SeenRobot
    derived: Any = None


class Range:
    """What the imitator keeps of a robot's LED for Eq. 8.29: its running minimum and maximum
    (mu_min, mu_max), and the rates of its continuous changes (steps no faster than
    `change_rate`, i.e. no reward events), whose median is the robot's drift."""

    def __init__(self, change_rate: float = 1.0, keep: int = 500) -> None:
        self.lo, self.hi = np.inf, -np.inf
        self.change_rate = change_rate
        self.rates: deque[float] = deque(maxlen=keep)
        self._last: tuple[float, float] | None = None

    def update(self, v: float, t: float | None = None) -> None:
        self.lo, self.hi = min(self.lo, v), max(self.hi, v)
        if t is not None:
            if self._last is not None and t > self._last[0]:
                rate = abs(v - self._last[1]) / (t - self._last[0])
                if 0.0 < rate <= self.change_rate:
                    self.rates.append(rate)
            self._last = (t, v)

    @property
    def span(self) -> float:
        return self.hi - self.lo if self.hi > self.lo else 0.0

    @property
    def drift(self) -> float:
        """Median rate of the continuous changes (0 before any)."""
        return float(np.median(self.rates)) if self.rates else 0.0


class Window:
    """O^I and the LED record of one observed robot."""

    def __init__(self, config: ImitationConfig,
                 derive: Callable[[Perception, SeenRobot], Any] | None = None) -> None:
        self.config = config
        self.derive = derive
        self.frames: deque[Frame] = deque(maxlen=config.window)
        self.led = Range(config.change_rate)
        self.first_seen: float | None = None
        self.missed = 0

    def add(self, p: Perception, d: SeenRobot) -> list[Frame] | None:
        """Record a tick in which D is seen; the stretch to imitate if D's well-being just changed."""
        if self.first_seen is None:
            if d.led == 0.0:
                # the LED is off until the robot's first command reaches the world; a drive that
                # really starts at 0 shows nothing to learn from until it changes either
                return None
            self.first_seen = p.t
        self.missed = 0
        self.led.update(d.led, p.t)
        last = self.frames[-1] if self.frames else None
        self.frames.append(Frame(p.t, p, d, self.derive(p, d) if self.derive else None))
        if last is None or p.t - self.first_seen < self.config.calibration_seconds:
            return None
        # the common case in O(1): the newest step is no significant change
        if abs(d.led - last.demonstrator.led) <= self.config.change_rate * max(p.t - last.t, 1e-9):
            return None
        leds = np.fromiter((f.demonstrator.led for f in self.frames), dtype=float, count=len(self.frames))
        times = np.fromiter((f.t for f in self.frames), dtype=float, count=len(self.frames))
        start = stretch(leds, times, self.config)
        if start is None:
            return None
        frames = list(self.frames)[start:]
        return frames if len(frames) >= self.config.min_steps else None

    def unseen(self) -> None:
        """A tick in which D is not in view: after `max_gap` of them the window restarts."""
        self.missed += 1
        if self.missed > self.config.max_gap:
            self.frames.clear()


def stretch(leds: np.ndarray, times: np.ndarray, config: ImitationConfig) -> int | None:
    """Start index of the quasi-monotonic stretch ending in a significant last step, else None."""
    if len(leds) < 2:
        return None
    steps = np.diff(leds)
    dt = np.maximum(np.diff(times), 1e-9)
    rates = steps / dt
    if abs(rates[-1]) <= config.change_rate:
        return None
    direction = 0.0
    i = len(steps) - 2  # steps[i] = leds[i + 1] - leds[i]
    while i >= 0:
        rate = rates[i]
        if abs(rate) > config.change_rate:
            break  # the previous significant change
        if abs(rate) > config.monotonic_tolerance:
            if direction == 0.0:
                direction = float(np.sign(rate))
            elif np.sign(rate) == -direction:
                break
        i -= 1
    return i + 1
