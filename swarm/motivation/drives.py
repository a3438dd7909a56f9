"""Drives: the functions mu_hat_i of Eq. 4.2-4.4, with threshold, priority and excitation (§4.2).

A `Drive` holds parameters only; its state is passed in and returned (the previous value mu_i,
the time it was computed, and a small `memory` of plain values such as the last d_q), so the
layer can checkpoint it. `value` computes

    mu_i(t) = max(0, mu_hat_i(I_m(t), dt, mu_i(t-1) + excitation * dt)),    dt = t - t_prev

i.e. the time-dependent excitation of §4.2.1 (a rate per simulated second) is added to the
previous value, then the perception-dependent part of the drive applies, and the result is kept
in R+ (Eq. 4.1). On the first step, and when a perception carries the same time as the previous
one, dt = 0: nothing that depends on elapsed time changes, events still do.

`threshold` is mu_i^theta, the border of the well-being region (§4.2: satisfied while
0 <= mu_i < mu_i^theta; here, as in Eq. 4.5, the border counts as satisfied); `priority` is the
scale of §4.2.2 ("a hierarchy of needs ... by means of an according scaling") applied to mu^p
in Eq. 4.5.

Two drives of the thesis ship here:

`PushDrive`, Eq. 7.2 (§7.1), over I_m = (d_g, d_q, alpha_q):
  0                                      if d_g < 1 m and d_q < 0.5 m and |alpha_q| < 20 deg
  max(0, mu(t-1) - approach_gain * v_q)  if |alpha_q| < 20 deg
  max(0, mu(t-1) + 0.01)                 otherwise
with approach_gain = 1/100 and v_q the closing speed to q. Reading of the sign: the thesis explains
the middle branch as "the small incentive -(Delta d_q/Delta t)/100, which is the bigger the
nearer the object gets", and §4.3/§5.3 give positive reward when mu falls. With Delta d_q taken
as d_q(t) - d_q(t-1) the printed formula would *raise* mu while the robot closes in, the
opposite of that sentence; so v_q here is the closing speed (d_q(t-1) - d_q(t)) / Delta t, and
mu falls while the robot approaches the object in front. `approach_gain = -0.01` gives the other
reading. Departures: v_q is 0 when the nearest object changed identity or was not in view at
the previous step (its distance then jumps without the robot moving), and when dt = 0; the
+0.01 of the last branch is per step as printed (not per second), and not added when dt = 0.

`CollectDeliverDrive`, §8.6.1: "A positive reward of 10 is given for collecting an object. Once
the object has reached one of those bases, it receives an additional positive reward. For the
yellow and red base the reward is 20 points. [...] For transporting an object to this base, a
robot receives 10,000 points." §8.6.2: "Reaching an object did not result in additional reward"
(collect_reward = 0). Since the strategy layer gets its reward from the fall of mu (Eq. 5.11:
r = -Delta mu for a jump, the step's excitation staying in rho, see `reward.py`), the drive is
built so that mu *falls by exactly that reward* on the event:

    mu(t) = max(0, mu(t-1) + excitation * dt - collect_reward * n_collected - sum of v_b delivered)

- A 'picked' event naming this robot pays collect_reward, once per object between two of the
  robot's deliveries (`collect_once`), so that dropping and re-seizing the same object is no
  source of reward (the thesis does not discuss this; it only says "collecting").
- A 'delivered' event naming this robot pays the base's value v_b (BaseConfig.value): 20 / 20 /
  10,000 in §8.6.1, whether the object was carried or pushed in.
- Excitation (default 0.1 per simulated second, i.e. Eq. 7.2's 0.01 per step at the 0.1-s
  control period) makes mu rise while nothing is achieved: a constant negative reward rate that,
  as in §7.1, "forces the robot to prefer faster strategies", and a well-being that visibly
  worsens while a robot is idle (observers look for changes of well-being, §8.2).
- mu starts at a *reserve* (`initial`, default 1000 * (collect_reward + largest base value)).
  Why: mu is in R+ (Eq. 4.1) and a reward is a fall of mu, so mu must be at least 10,000 before
  a 10,000 delivery can be paid in full; and over a run mu can only fall as much as it rose or
  started high. A bounded mu refilled by excitation would cap the reward per second at the
  excitation rate (which must stay below theta_R to count as a reward rate), and every strategy
  would earn the same; a refill by a jump would be a negative transition reward for whatever
  the robot did then. A large start value keeps every reward exact for 1000 best deliveries
  (the thesis' experiments use about 50 per robot); once it runs out, the fall is cut at 0 and
  the robot, "satiated", gets less (the layer's r then shows the smaller fall).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from swarm.motivation.config import RESERVE_DELIVERIES as RESERVE_DELIVERIES  # the default reserve
from swarm.motivation.config import collect_reserve
from swarm.motivation.preprocess import NO_OBJECT, OwnEvent, PushFeatures, own_events, push_features
from swarm.protocol import Perception

Memory = Mapping[str, Any]
"""A drive's memory between steps: plain values only (float, int, str, None, tuples of int)."""


def _check(name: str, value: float, *, lo: float = -math.inf, lo_open: bool = False,
           hi: float = math.inf) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if value < lo or (lo_open and value == lo) or value > hi:
        raise ValueError(f"{name} = {value!r} is out of range")


@dataclass(frozen=True, kw_only=True)
class Drive(ABC):
    """One drive mu_hat_i (Eq. 4.2-4.4) with its threshold, priority and excitation (§4.2)."""

    name: str = "drive"
    """Name of the drive (unique within a layer)."""
    threshold: float = 0.0
    """mu_i^theta, border of the well-being region: satisfied when mu_i <= threshold (§4.2)."""
    priority: float = 1.0
    """Scale of this drive's mu^p (§4.2.2, hierarchy of needs); > 0."""
    excitation: float = 0.0
    """Time-dependent rise of mu_i per simulated second (§4.2.1); >= 0."""
    initial: float = 0.0
    """mu_i before the first perception; >= 0."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        _check("threshold", self.threshold, lo=0.0)
        _check("priority", self.priority, lo=0.0, lo_open=True)
        _check("excitation", self.excitation, lo=0.0)
        _check("initial", self.initial, lo=0.0)

    def initial_memory(self) -> dict[str, Any]:
        """The drive's memory before the first perception."""
        return {}

    @abstractmethod
    def features(self, p: Perception, robot_id: str) -> Any:
        """This drive's part of I_m, preprocessed from the raw perception of robot `robot_id`."""

    def value(self, features: Any, t: float, prev_t: float | None, prev_mu: float,
              memory: Memory) -> tuple[float, dict[str, Any]]:
        """mu_i(t) = mu_hat_i(I_m(t), t, mu_i(t-1)) (Eq. 4.3) with excitation (§4.2.1), and the new
        memory. `prev_t` is the time of `prev_mu` (None before the first perception)."""
        dt = 0.0 if prev_t is None else t - prev_t
        if dt < 0.0:
            raise ValueError(f"time went backwards: t = {t!r} after {prev_t!r}")
        mu, new_memory = self._update(features, dt, prev_mu + self.excitation * dt, memory)
        return max(0.0, float(mu)), new_memory

    @abstractmethod
    def _update(self, features: Any, dt: float, prev_mu: float,
                memory: Memory) -> tuple[float, dict[str, Any]]:
        """The perception-dependent part of mu_hat_i, given the excited previous value."""


@dataclass(frozen=True, kw_only=True)
class PushDrive(Drive):
    """Push an object to the goal base: the single drive of Eq. 7.2 over I_m = (d_g, d_q, alpha_q)."""

    name: str = "push"
    goal_base: str
    """Id of the goal base g (§7.1: the yellow base)."""
    goal_distance: float = 1.0
    """Eq. 7.2: the robot is at the goal when d_g < this (m)."""
    object_distance: float = 0.5
    """Eq. 7.2: the object is in the gripper when d_q < this (m) and it is in front."""
    angle: float = math.radians(20.0)
    """Eq. 7.2: the object is in front when |alpha_q| < this (rad; 20 deg)."""
    increment: float = 0.01
    """Eq. 7.2, last branch: rise of mu per step while no object is in front."""
    approach_gain: float = 0.01
    """Eq. 7.2, middle branch: mu falls by this times the closing speed (m/s) to the object."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.goal_base, str) or not self.goal_base:
            raise ValueError(f"goal_base must be a base id, got {self.goal_base!r}")
        _check("goal_distance", self.goal_distance, lo=0.0, lo_open=True)
        _check("object_distance", self.object_distance, lo=0.0, lo_open=True)
        _check("angle", self.angle, lo=0.0, lo_open=True, hi=math.pi)
        _check("increment", self.increment, lo=0.0)
        _check("approach_gain", self.approach_gain)

    def initial_memory(self) -> dict[str, Any]:
        return {"d_q": None, "q": NO_OBJECT}

    def features(self, p: Perception, robot_id: str) -> PushFeatures:
        """I_m = (d_g, d_q, alpha_q) of Eq. 7.1 (`robot_id` is not needed: I is robot-centric)."""
        return push_features(p, self.goal_base)

    def _update(self, f: PushFeatures, dt: float, prev_mu: float,
                memory: Memory) -> tuple[float, dict[str, Any]]:
        """Eq. 7.2 (see the module docstring for the reading of Delta d_q)."""
        in_front = abs(f.alpha_q) < self.angle
        seen = math.isfinite(f.d_q)
        new_memory = {"d_q": float(f.d_q) if seen else None, "q": int(f.q) if seen else NO_OBJECT}
        if f.d_g < self.goal_distance and f.d_q < self.object_distance and in_front:
            return 0.0, new_memory
        if in_front:
            last_d_q = memory.get("d_q")
            same = seen and last_d_q is not None and memory.get("q") == f.q
            closing = (last_d_q - f.d_q) / dt if same and dt > 0.0 else 0.0
            return max(0.0, prev_mu - self.approach_gain * closing), new_memory
        return max(0.0, prev_mu + (self.increment if dt > 0.0 else 0.0)), new_memory


@dataclass(frozen=True, kw_only=True)
class CollectDeliverDrive(Drive):
    """Collect objects and deliver them to bases of different value (§8.6.1, §8.6.2)."""

    name: str = "collect_deliver"
    base_values: Mapping[str, float]
    """Reward of a delivery per base id (BaseConfig.value: 20 / 20 / 10,000 in §8.6.1)."""
    collect_reward: float = 10.0
    """Reward for collecting an object (§8.6.1: 10; §8.6.2: 0)."""
    collect_once: bool = True
    """Pay for collecting an object only once between two of the robot's deliveries."""
    excitation: float = 0.1
    initial: float | None = None  # type: ignore[assignment]
    """mu before the first perception, the reserve rewards are paid from; None:
    RESERVE_DELIVERIES * (collect_reward + largest base value)."""
    _values: dict[str, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = {}
        for base, v in dict(self.base_values).items():
            _check(f"base_values[{base!r}]", v)
            values[str(base)] = float(v)
        object.__setattr__(self, "base_values", MappingProxyType(values))
        object.__setattr__(self, "_values", values)
        _check("collect_reward", self.collect_reward, lo=0.0)
        if self.initial is None:
            object.__setattr__(self, "initial", collect_reserve(self.collect_reward, values.values()))
        super().__post_init__()

    def initial_memory(self) -> dict[str, Any]:
        return {"collected": ()}

    def features(self, p: Perception, robot_id: str) -> tuple[OwnEvent, ...]:
        """This robot's 'picked' and 'delivered' events of this tick, in order."""
        return own_events(p, robot_id)

    def reward_of(self, event: OwnEvent) -> float:
        """What one event pays, ignoring `collect_once` (§8.6.1)."""
        if event.kind == "picked":
            return float(self.collect_reward)
        if event.kind == "delivered":
            if event.base not in self._values:
                known = ", ".join(sorted(self._values)) or "none"
                raise ValueError(f"delivery to unknown base {event.base!r}; known bases: {known}")
            return self._values[event.base]
        return 0.0

    def _update(self, events: tuple[OwnEvent, ...], dt: float, prev_mu: float,
                memory: Memory) -> tuple[float, dict[str, Any]]:
        """mu falls by the reward of each collect and delivery event (module docstring)."""
        collected = set(memory.get("collected", ()))
        paid = 0.0
        for e in events:
            if e.kind == "picked":
                if self.collect_once and e.object in collected:
                    continue
                collected.add(e.object)
            elif e.kind == "delivered":
                collected.clear()
            paid += self.reward_of(e)
        return max(0.0, prev_mu - paid), {"collected": tuple(sorted(collected))}
