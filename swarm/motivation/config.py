"""Configuration of the motivation layer: the `[motivation]` table of a scenario, and `build`.

One drive per robot, as in the thesis' experiments: `push` (Eq. 7.2, §7.1) or `collect_deliver`
(§8.6). `MotivationConfig` is declared with `swarm.params` like every config table, so loading it
from TOML (or making it in code) fails at start with a `ConfigError` naming the key, the value and
what is allowed; `check_drive` checks what needs the scenario's bases; `build_drive` and `build`
make the drive and the layer.

Light on purpose: loading a scenario (swarm.config) imports this module, so it imports nothing of
the layer itself (no numpy, no drives); `build_drive` and `build` import the layer when called.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from swarm import params
from swarm.errors import ConfigError
from swarm.params import Invalid, Params, param

if TYPE_CHECKING:
    from swarm.motivation.drives import Drive
    from swarm.motivation.layer import MotivationLayer

DRIVES = ("push", "collect_deliver")
"""Names of the shipped drives."""

THRESHOLD_REWARD = 1.0
"""Default theta_R, per simulated second. The thesis gives no value. What it fixes: theta_RV =
k * theta_R with 0 < k < 1 (§5.5.3) and theta_RV = 0.01 (§7.2), so theta_R > 0.01. What the
drives need: the continuous changes must stay below it and the events above it. Eq. 7.2 changes
mu by 0.01 per step (0.1/s at the 0.1-s control period) and by at most v/100 per step while
approaching (v <= 0.2 m/s, Tab. 9.2: 0.02/s); the collect/deliver excitation is 0.1/s. The
smallest event of §8.6.1, 10, in one 0.1-s tick is 100/s. 1/s sits a decade above these rates
(valid for control periods down to 0.01 s) and two decades below the events (for periods up to 10 s);
any fall of mu by more than theta_R * Delta t in one step (0.1 at 10 Hz) is a transition."""

RESERVE_DELIVERIES = 1000
"""Default reserve of `CollectDeliverDrive`: this many best collect-and-deliver cycles."""


def collect_reserve(collect_reward: float, base_values: Iterable[float]) -> float:
    """The collect_deliver drive's default mu before the first perception, the reserve its rewards
    are paid from: RESERVE_DELIVERIES * (collect_reward + the largest base value, at least 0)."""
    return RESERVE_DELIVERIES * (collect_reward + max([0.0, *base_values]))


_KEY = "motivation"


@dataclass(frozen=True)
class MotivationConfig(Params, key=_KEY):
    """The `[motivation]` table: which drive the robots have and its parameters (§4, §5.3)."""

    drive: str = param("collect_deliver", choices=DRIVES)
    """Drive: "push" (Eq. 7.2, push an object to `goal_base`, §7.1) or "collect_deliver" (reward
    for collecting an object, then the base's value on delivery, §8.6)."""
    goal_base: str | None = param(None)
    """push: id of the goal base g; None = the scenario's only base."""
    collect_reward: float = param(10.0, lo=0.0)
    """collect_deliver: reward for collecting an object (§8.6.1: 10; §8.6.2: 0)."""
    threshold_reward: float = param(THRESHOLD_REWARD, gt=0.0)
    """theta_R of Eq. 5.11 per simulated second: a faster change of mu is a transition reward,
    a slower one a reward rate (the thesis gives no value; see THRESHOLD_REWARD)."""
    threshold: float = param(0.0, lo=0.0)
    """mu^theta: the drive is satisfied (in its well-being region) when mu <= threshold (§4.2)."""
    priority: float = param(1.0, gt=0.0)
    """Scale of the drive's mu^p (Eq. 4.5, hierarchy of needs §4.2.2); > 0."""
    excitation: float | None = param(None, lo=0.0)
    """Rise of mu per simulated second (§4.2.1); None = the drive's own: push 0 (Eq. 7.2 has its
    own +0.01 per step), collect_deliver 0.1."""
    initial: float | None = param(None, lo=0.0)
    """mu before the first perception; None = push 0, collect_deliver 1000 * (collect_reward +
    best base value), the reserve its rewards are paid from."""
    approach_gain: float = param(0.01)
    """push: mu falls by this times the closing speed to the object in front (Eq. 7.2's 1/100;
    negative for the literal sign reading, see swarm.motivation.drives)."""

    def check(self) -> None:
        if self.goal_base == "":
            raise Invalid("goal_base", "'' is not allowed; give a base id from world.bases")


def from_table(table: Mapping[str, object]) -> MotivationConfig:
    """A config from a parsed `[motivation]` TOML table; unknown keys are errors."""
    return params.build(MotivationConfig, table, _KEY)


def _goal_base(cfg: MotivationConfig, bases: list[str]) -> str:
    allowed = " | ".join(repr(b) for b in bases)
    if cfg.goal_base is None:
        if len(bases) == 1:
            return bases[0]
        if not bases:
            raise ConfigError(f"{_KEY}.goal_base: the push drive needs a goal base and the "
                              "scenario has no world.bases")
        raise ConfigError(f"{_KEY}.goal_base: missing; the push drive needs one of {allowed}")
    if cfg.goal_base not in bases:
        raise ConfigError(f"{_KEY}.goal_base: {cfg.goal_base!r} is not allowed; use one of "
                          f"{allowed or '(no bases in world.bases)'}")
    return cfg.goal_base


def _drive_arguments(cfg: MotivationConfig, base_values: Mapping[str, float]) -> tuple[str, dict[str, Any]]:
    """The drive `cfg` describes for bases worth `base_values`: its name and keyword arguments."""
    values: dict[str, float] = {}
    for base, v in base_values.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"world.bases.{base}.value: expected a finite number, got {v!r}")
        values[str(base)] = float(v)
    common: dict[str, Any] = {"threshold": cfg.threshold, "priority": cfg.priority}
    if cfg.excitation is not None:
        common["excitation"] = cfg.excitation
    if cfg.drive == "push":
        return "push", {"goal_base": _goal_base(cfg, list(values)), "approach_gain": cfg.approach_gain,
                        "initial": 0.0 if cfg.initial is None else cfg.initial, **common}
    return "collect_deliver", {"base_values": values, "collect_reward": cfg.collect_reward,
                               "initial": cfg.initial, **common}


def check_drive(cfg: MotivationConfig, base_values: Mapping[str, float]) -> None:
    """Raise what `build_drive(cfg, base_values)` would raise, without importing the drives.

    Beyond the ConfigErrors of the bases, a valid `cfg` makes a drive the drives' own checks refuse
    (ValueError, as they raise it) only with a push goal base whose id is empty or a collect_deliver
    reserve that is not finite."""
    name, kwargs = _drive_arguments(cfg, base_values)
    if name == "push" and not kwargs["goal_base"]:
        raise ValueError(f"goal_base must be a base id, got {kwargs['goal_base']!r}")
    if name == "collect_deliver" and kwargs["initial"] is None:
        reserve = collect_reserve(cfg.collect_reward, kwargs["base_values"].values())
        if not math.isfinite(reserve):
            raise ValueError(f"initial must be a finite number, got {reserve!r}")


def build_drive(cfg: MotivationConfig, base_values: Mapping[str, float]) -> Drive:
    """The drive `cfg` describes, for a scenario whose bases are worth `base_values`."""
    from swarm.motivation.drives import CollectDeliverDrive, PushDrive

    name, kwargs = _drive_arguments(cfg, base_values)
    return (PushDrive if name == "push" else CollectDeliverDrive)(**kwargs)


def build(cfg: MotivationConfig, base_values: Mapping[str, float]) -> MotivationLayer:
    """The motivation layer for `cfg`; `base_values` is {base id: BaseConfig.value}."""
    from swarm.motivation.layer import MotivationLayer

    return MotivationLayer([build_drive(cfg, base_values)], threshold_reward=cfg.threshold_reward)
