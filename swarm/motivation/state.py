"""The motivation layer's state and output at one step, serialisable for checkpoints (§4, §5.3).

`MotivationState` is everything the layer knows after a perception: mu (Eq. 4.1), mu^p
(Eq. 4.5), the active drive, the reward split (r, rho) of Eq. 5.11 for the last step, the
well-being shown on the LED, and what each drive remembers for its next step. The layer is
resumed from it exactly; `to_dict` / `from_dict` turn it into plain data (floats, ints, str,
None, lists and dicts of them) for a versioned, non-pickle checkpoint.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

SCHEMA_VERSION = 1
"""Version of the `to_dict` format."""


def _plain(v: Any) -> Any:
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


def _frozen(v: Any, key: str) -> Any:
    if isinstance(v, list | tuple):
        return tuple(_frozen(x, key) for x in v)
    if v is None or isinstance(v, bool | int | str):
        return v
    if isinstance(v, float) and math.isfinite(v):
        return v
    raise ValueError(f"{key}: {v!r} is not a plain value (finite float, int, str, None, list)")


def _floats(d: Mapping[str, Any], key: str, n: int | None = None) -> tuple[float, ...]:
    v = d.get(key)
    if not isinstance(v, list | tuple):
        raise ValueError(f"motivation state: {key} must be a list of numbers, got {v!r}")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ValueError(f"motivation state: {key} holds {x!r}; give finite numbers")
        out.append(float(x))
    if n is not None and len(out) != n:
        raise ValueError(f"motivation state: {key} has {len(out)} values for {n} drives")
    return tuple(out)


@dataclass(frozen=True)
class MotivationState:
    """State and output of the motivation layer after one perception (§4, Eq. 4.5, Eq. 5.11)."""

    names: tuple[str, ...]
    """Drive names, in the layer's order."""
    t: float | None
    """Simulated time of the last perception (None before the first)."""
    mu: tuple[float, ...]
    """Motivation vector mu, Eq. 4.1 (>= 0)."""
    mu_p: tuple[float, ...]
    """Prioritisation vector mu^p, Eq. 4.5, scaled by priority."""
    active: int
    """Index of the active drive: the least satisfied (largest mu^p)."""
    r: tuple[float, ...]
    """Transition reward of the last step per drive, Eq. 5.11 (-Delta mu on a jump, else 0)."""
    rho: tuple[float, ...]
    """Reward rate of the last step per drive, Eq. 5.11 (-Delta mu / Delta t, else 0), per s."""
    wellbeing: float
    """Overall well-being shown on the LED: -||mu^p||_2, 0 = content (§4.3, §8.5)."""
    memory: tuple[Mapping[str, Any], ...]
    """What each drive remembers for its next step (plain values)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "memory", tuple(MappingProxyType(dict(m)) for m in self.memory))

    @property
    def active_name(self) -> str:
        """Name of the active drive."""
        return self.names[self.active]

    @property
    def satisfied(self) -> tuple[bool, ...]:
        """Per drive: whether it is satisfied, mu^p_i = 0, i.e. mu_i <= mu_i^theta (§4.2).

        The thesis' region is 0 <= mu_i < mu_i^theta; the border is counted in here, as Eq. 4.5
        does, so that a drive with threshold 0 (Eq. 7.2's) is satisfied at mu_i = 0."""
        return tuple(m == 0.0 for m in self.mu_p)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for a checkpoint or a status message; `from_dict` inverts it."""
        return {
            "version": SCHEMA_VERSION,
            "names": list(self.names),
            "t": None if self.t is None else float(self.t),
            "mu": [float(x) for x in self.mu],
            "mu_p": [float(x) for x in self.mu_p],
            "active": int(self.active),
            "r": [float(x) for x in self.r],
            "rho": [float(x) for x in self.rho],
            "wellbeing": float(self.wellbeing),
            "memory": [_plain(m) for m in self.memory],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MotivationState:
        """The state `to_dict` wrote; ValueError naming the bad key otherwise."""
        if not isinstance(d, Mapping):
            raise ValueError(f"motivation state must be a table, got {type(d).__name__}")
        if d.get("version") != SCHEMA_VERSION:
            raise ValueError(f"motivation state: version {d.get('version')!r} is not supported; "
                             f"this code reads version {SCHEMA_VERSION}")
        names = d.get("names")
        if not isinstance(names, list | tuple) or not names or \
                not all(isinstance(n, str) for n in names):
            raise ValueError(f"motivation state: names must be a list of drive names, got {names!r}")
        n = len(names)
        t = d.get("t")
        if t is not None and (isinstance(t, bool) or not isinstance(t, int | float)
                              or not math.isfinite(t)):
            raise ValueError(f"motivation state: t must be a finite number or null, got {t!r}")
        mu = _floats(d, "mu", n)
        if any(x < 0.0 for x in mu):
            raise ValueError(f"motivation state: mu must be >= 0 (Eq. 4.1), got {list(mu)!r}")
        active = d.get("active")
        if isinstance(active, bool) or not isinstance(active, int) or not 0 <= active < n:
            raise ValueError(f"motivation state: active must be a drive index in [0, {n - 1}], "
                             f"got {active!r}")
        wellbeing = d.get("wellbeing")
        if isinstance(wellbeing, bool) or not isinstance(wellbeing, int | float) \
                or not math.isfinite(wellbeing):
            raise ValueError(f"motivation state: wellbeing must be a finite number, got {wellbeing!r}")
        memory = d.get("memory")
        if not isinstance(memory, list | tuple) or len(memory) != n \
                or not all(isinstance(m, Mapping) for m in memory):
            raise ValueError(f"motivation state: memory must be a list of {n} tables, got {memory!r}")
        return cls(names=tuple(names), t=None if t is None else float(t), mu=mu,
                   mu_p=_floats(d, "mu_p", n), active=active, r=_floats(d, "r", n),
                   rho=_floats(d, "rho", n), wellbeing=float(wellbeing),
                   memory=tuple({str(k): _frozen(v, f"memory[{i}].{k}") for k, v in m.items()}
                                for i, m in enumerate(memory)))
