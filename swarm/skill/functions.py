"""Skill definition (§6.1.3, §6.2, Def. 6.1-6.5): perception, extraction, control and error
functions, skills, the progress function and the calibration of its thresholds C_s and C_a.

A perception I(t) in I_a is a set of triples (id_o, id_p, v) (§6.1.3); here it is the mapping
`Percept` from (object id, feature name) to the value, which is the same set with the key made
unique. A skill (Def. 6.4) is a tuple of error functions that do not name their objects; the
strategy's action ⟨(f_e^1, o^1), ..., (f_e^N, o^N)⟩ (Eq. 6.7) is a `BoundSkill`. An error function
(Def. 6.3) reads one feature through the plain extraction function `Feature` (Def. 6.1); the
composed extraction `SumOf` (Example 6.1) is provided for skills defined by hand.

Choices where the thesis is open or inconsistent:

- The text after Eq. 6.5 says "If W > C_s the skill is considered successfully finished"; Eq. 6.5
  itself (f_p = 1 for W <= C_s) is followed: success when W <= C_s, failure when W >= C_a.
- "increase" (Eq. 6.2) is 1/|v|, unbounded at v = 0; |v| is floored at `INCREASE_FLOOR`, so the
  error never exceeds 1/INCREASE_FLOOR.
- Calibration (end of §6.2, "the values of W calculated from the error functions with extremal
  values for the extraction functions decreased and increased by a small tolerance"): the
  extremes are kept per feature name, across objects, because a skill is unbound and its
  thresholds must hold for whichever objects it is later bound to. See `thresholds`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from swarm.errors import SwarmError

Percept = dict[tuple[str, str], float]
"""One perception I(t) of I_a (§6.1.3): (object id, feature name) -> value."""

Values = float | np.ndarray
"""A value of an extraction function, or an array of candidate values (vectorised forms)."""

INCREASE_FLOOR = 1e-6
"""Smallest |v| the "increase" control function divides by (Eq. 6.2 is unbounded at 0)."""


class SkillError(SwarmError, ValueError):
    """A skill, an error function or their input is malformed (unknown control, empty skill, ...)."""


class MissingFeatureError(SkillError, KeyError):
    """A perception lacks the (object, feature) value an extraction function reads."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


# --- perception (§6.1.3) ---------------------------------------------------------------------

def triples(percept: Mapping[tuple[str, str], float]) -> list[tuple[str, str, float]]:
    """The perception as the thesis writes it, the triples (id_o, id_p, v), sorted by key."""
    return [(o, p, float(v)) for (o, p), v in sorted(percept.items())]


def from_triples(items: Iterable[tuple[str, str, float]]) -> Percept:
    """The `Percept` of triples (id_o, id_p, v); a key given twice is a SkillError."""
    out: Percept = {}
    for o, p, v in items:
        if (o, p) in out:
            raise SkillError(f"perception names ({o!r}, {p!r}) twice; give one value per object feature")
        out[(o, p)] = float(v)
    return out


def objects(percept: Mapping[tuple[str, str], Any]) -> list[str]:
    """The object ids id_o of a perception, sorted and unique."""
    return sorted({o for o, _ in percept})


def _read(percept: Mapping[tuple[str, str], Any], obj: str, feature: str) -> Any:
    try:
        return percept[(obj, feature)]
    except KeyError:
        raise MissingFeatureError(f"perception has no {feature!r} of object {obj!r}") from None


# --- extraction functions (Def. 6.1) ---------------------------------------------------------

class Extraction(Protocol):
    """f_ext: I_a -> R (Def. 6.1), applied to one object."""

    def extract(self, percept: Mapping[tuple[str, str], float], obj: str | None = None) -> float: ...


@dataclass(frozen=True)
class Feature:
    """Def. 6.1, simplest form: the value of feature `name` of the target object."""

    name: str
    """Perceptual feature id_p, e.g. "distance"."""

    def extract(self, percept: Mapping[tuple[str, str], float], obj: str | None = None) -> float:
        """percept[(obj, name)]; MissingFeatureError if the perception lacks it."""
        if obj is None:
            raise SkillError(f"feature {self.name!r} needs a target object to extract from")
        return float(_read(percept, obj, self.name))


@dataclass(frozen=True)
class SumOf:
    """Def. 6.1, composed form: the sum of other extraction functions, each on its own object
    (Example 6.1: ball distance + goal distance)."""

    parts: tuple[tuple[Extraction, str | None], ...]
    """(extraction function, object it is applied to) pairs."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(tuple(p) for p in self.parts))
        if not self.parts:
            raise SkillError("SumOf needs at least one (extraction, object) part")

    def extract(self, percept: Mapping[tuple[str, str], float], obj: str | None = None) -> float:
        """Sum of the parts' values; `obj` is unused (the parts name their objects)."""
        return float(sum(f.extract(percept, o) for f, o in self.parts))


# --- control functions (Def. 6.2, Eq. 6.1-6.3) -----------------------------------------------

def decrease(v_i: Values, v_j: Values, delta: float = 0.0) -> Values:
    """f_c = |v_j|, Eq. 6.1 (v_i and delta unused); elementwise on arrays."""
    return np.abs(np.asarray(v_j, dtype=float))


def increase(v_i: Values, v_j: Values, delta: float = 0.0) -> Values:
    """f_c = 1 / max(|v_j|, INCREASE_FLOOR), Eq. 6.2 with a floor (v_i and delta unused)."""
    return 1.0 / np.maximum(np.abs(np.asarray(v_j, dtype=float)), INCREASE_FLOOR)


def keep(v_i: Values, v_j: Values, delta: float = 0.0) -> Values:
    """f_c = |v_i - delta - v_j|, Eq. 6.3: move the value by delta from the reference v_i."""
    return np.abs(np.asarray(v_i, dtype=float) - delta - np.asarray(v_j, dtype=float))


ControlFunction = Callable[[Values, Values, float], Values]

CONTROL_FUNCTIONS: dict[str, ControlFunction] = {"decrease": decrease, "increase": increase, "keep": keep}
"""The control functions by name; each is f_c(v_i, v_j, delta=0.0)."""


# --- error functions and skills (Def. 6.3, Def. 6.4) -----------------------------------------

@dataclass(frozen=True)
class ErrorFunction:
    """f_e(I(t_i), I(t_j)) = f_c(f_ext(I(t_i)), f_ext(I(t_j))), Eq. 6.4, with f_ext = Feature(feature).

    Unbound: the object is given when the skill is bound (Eq. 6.7)."""

    feature: str
    """Perceptual feature the extraction function reads."""
    control: str
    """Name of the control function, a key of CONTROL_FUNCTIONS."""
    delta: float = 0.0
    """delta of "keep" (Eq. 6.3); must be 0 for the other controls, which ignore it."""

    def __post_init__(self) -> None:
        if not isinstance(self.feature, str) or not self.feature:
            raise SkillError(f"error function feature must be a non-empty name, got {self.feature!r}")
        if self.control not in CONTROL_FUNCTIONS:
            raise SkillError(f"unknown control function {self.control!r}; "
                             f"use one of {', '.join(CONTROL_FUNCTIONS)}")
        delta = float(self.delta)
        if not math.isfinite(delta):
            raise SkillError(f"delta must be finite, got {self.delta!r}")
        if self.control != "keep" and delta != 0.0:
            raise SkillError(f"delta {delta!r} has no effect on {self.control!r}; only 'keep' takes one")
        object.__setattr__(self, "delta", delta)

    @property
    def name(self) -> str:
        """E.g. "decrease distance", "keep distance by 2.0"."""
        base = f"{self.control} {self.feature}"
        return f"{base} by {self.delta!r}" if self.control == "keep" else base

    @property
    def extraction(self) -> Feature:
        """Its extraction function f_ext (Def. 6.1)."""
        return Feature(self.feature)

    def value(self, v_i: Values, v_j: Values) -> Values:
        """f_c(v_i, v_j) on extracted values (Eq. 6.4); arrays give arrays."""
        return CONTROL_FUNCTIONS[self.control](v_i, v_j, self.delta)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: feature, control, delta."""
        return {"feature": self.feature, "control": self.control, "delta": self.delta}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ErrorFunction:
        """The error function of `to_dict`; SkillError naming a missing key."""
        try:
            return cls(d["feature"], d["control"], d.get("delta", 0.0))
        except (KeyError, TypeError) as e:
            raise SkillError(f"error function needs feature and control, got {d!r}") from e


@dataclass(frozen=True)
class Skill:
    """s = (f_e^1, ..., f_e^N), Def. 6.4; the tuple is also the skill's identifier (hashable)."""

    errors: tuple[ErrorFunction, ...]
    """The error functions, each an aspect of the skill's goal."""

    def __post_init__(self) -> None:
        errors = tuple(self.errors)
        if not errors:
            raise SkillError("a skill needs at least one error function")
        if not all(isinstance(e, ErrorFunction) for e in errors):
            raise SkillError(f"a skill is a tuple of ErrorFunction, got {errors!r}")
        object.__setattr__(self, "errors", errors)

    @property
    def name(self) -> str:
        """E.g. "decrease angle + decrease distance"."""
        return " + ".join(e.name for e in self.errors)

    @property
    def features(self) -> tuple[str, ...]:
        """Feature names its error functions read, unique, in order of first use."""
        return tuple(dict.fromkeys(e.feature for e in self.errors))

    def __len__(self) -> int:
        return len(self.errors)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: {"errors": [error function dicts]}."""
        return {"errors": [e.to_dict() for e in self.errors]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Skill:
        """The skill of `to_dict`."""
        if not isinstance(d, Mapping) or not isinstance(d.get("errors"), list | tuple):
            raise SkillError(f"a skill is a table with a list 'errors', got {d!r}")
        return cls(tuple(ErrorFunction.from_dict(e) for e in d["errors"]))


@dataclass(frozen=True)
class BoundSkill:
    """The action ⟨(f_e^1, o^1), ..., (f_e^N, o^N)⟩ of Eq. 6.7: a skill applied to N objects."""

    skill: Skill
    """The unbound skill."""
    objects: tuple[str, ...]
    """o^k, the object of the k-th error function."""
    _keys: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        objs = tuple(self.objects)
        if len(objs) != len(self.skill.errors):
            raise SkillError(f"skill {self.skill.name!r} needs {len(self.skill.errors)} objects, "
                             f"got {len(objs)}")
        object.__setattr__(self, "objects", objs)
        pairs = tuple((o, e.feature) for e, o in zip(self.skill.errors, objs))
        object.__setattr__(self, "_keys", pairs)

    @property
    def name(self) -> str:
        """E.g. "decrease angle(ball) + decrease distance(ball)"."""
        return " + ".join(f"{e.name}({o})" for e, o in zip(self.skill.errors, self.objects))

    @property
    def keys(self) -> tuple[tuple[str, str], ...]:
        """(object, feature) pairs it reads, unique, in order of its error functions."""
        return tuple(dict.fromkeys(self._keys))

    def W(self, ref: Mapping[tuple[str, str], float], current: Mapping[tuple[str, str], float]) -> float:
        """W(I(t_i), I(t_j)) = sum_k f_e^k(I(t_i), I(t_j)) (Eq. 6.5); ref = I(t_i), current = I(t_j)."""
        total = 0.0
        for e, key in zip(self.skill.errors, self._keys):
            total += float(e.value(float(_read(ref, *key)), float(_read(current, *key))))
        return total

    def errors(self, ref: Mapping[tuple[str, str], float],
               current: Mapping[tuple[str, str], float]) -> tuple[float, ...]:
        """Each error function's value f_e^k(I(t_i), I(t_j)), the terms of W (Eq. 6.5)."""
        return tuple(float(e.value(float(_read(ref, *key)), float(_read(current, *key))))
                     for e, key in zip(self.skill.errors, self._keys))

    def W_predicted(self, ref: Mapping[tuple[str, str], float],
                    predicted: Mapping[tuple[str, str], Any]) -> np.ndarray:
        """sum_k e_k^M(t+1) per candidate (Eq. 6.12-6.13): `predicted` maps (object, feature) to the
        candidates' predicted next values, 1-D arrays of one length."""
        total: np.ndarray | None = None
        for e, key in zip(self.skill.errors, self._keys):
            v = np.asarray(_read(predicted, *key), dtype=float)
            if v.ndim != 1 or (total is not None and v.shape != total.shape):
                raise SkillError(f"predicted {key!r} has shape {v.shape}; give 1-D arrays of one length")
            err = e.value(float(_read(ref, *key)), v)
            total = err if total is None else total + err
        assert total is not None  # a skill has at least one error function
        return total


# --- progress function (Def. 6.5, Eq. 6.5) ---------------------------------------------------

def _check_thresholds(c_s: float, c_a: float) -> None:
    if not (math.isfinite(c_s) and math.isfinite(c_a) and c_s < c_a):
        raise SkillError(f"thresholds need C_s < C_a, both finite; got C_s={c_s!r}, C_a={c_a!r}")


def progress(W: Values, c_s: float, c_a: float) -> Values:
    """f_p of Eq. 6.5: 0 if W >= C_a, (C_a - W) / (C_a - C_s) between, 1 if W <= C_s."""
    _check_thresholds(c_s, c_a)
    return np.clip((c_a - np.asarray(W, dtype=float)) / (c_a - c_s), 0.0, 1.0)


def status(W: float, c_s: float, c_a: float) -> str:
    """"success" if W <= C_s, "failure" (abort) if W >= C_a, "running" otherwise (Eq. 6.5)."""
    _check_thresholds(c_s, c_a)
    if W <= c_s:
        return "success"
    if W >= c_a:
        return "failure"
    return "running"


# --- calibration of C_s and C_a (end of §6.2) ------------------------------------------------

class Extremes:
    """Smallest and largest value seen of each feature: per (object, feature) and pooled over all
    objects (see module docstring).

    A bound skill is calibrated on its own objects' ranges: the extraction functions whose
    extremal values §6.2 monitors are bound to objects, and the ranges differ (the robot can
    stand on a base, but an object stops at its jaws). An unbound skill uses the pooled range.
    Non-finite values (e.g. an object out of sight reported as inf) are ignored."""

    def __init__(self) -> None:
        self._lo: dict[Any, float] = {}
        self._hi: dict[Any, float] = {}

    def _widen(self, key: Any, v: float) -> None:
        if key not in self._lo:
            self._lo[key] = self._hi[key] = v
        else:
            self._lo[key] = min(self._lo[key], v)
            self._hi[key] = max(self._hi[key], v)

    def update(self, percept: Mapping[tuple[str, str], float]) -> None:
        """Widen the ranges by the values of one perception."""
        for (obj, feature), v in percept.items():
            v = float(v)
            if not math.isfinite(v):
                continue
            self._widen(feature, v)
            self._widen((obj, feature), v)

    def seen(self, feature: str, obj: str | None = None) -> bool:
        """Whether any value of `feature` (of `obj`, if given) was seen."""
        return (feature if obj is None else (obj, feature)) in self._lo

    def features_of(self, obj: str) -> tuple[str, ...]:
        """The features of `obj` seen so far, in the order first seen."""
        return tuple(k[1] for k in self._lo if isinstance(k, tuple) and k[0] == obj)

    def range(self, feature: str, obj: str | None = None) -> tuple[float, float]:
        """(lo, hi) of `feature` (of `obj`, if given); SkillError if it was never seen."""
        key = feature if obj is None else (obj, feature)
        if key not in self._lo:
            what = feature if obj is None else f"{feature} of {obj}"
            raise SkillError(f"feature {what!r} was never perceived; explore before calibrating")
        return self._lo[key], self._hi[key]

    def to_dict(self) -> dict[str, Any]:
        """Plain data: {"feature": [lo, hi], "object/feature": [lo, hi]}."""
        name = {k: (k if isinstance(k, str) else f"{k[0]}/{k[1]}") for k in self._lo}
        return {name[k]: [self._lo[k], self._hi[k]] for k in sorted(self._lo, key=name.get)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Extremes:
        """The extremes of `to_dict`."""
        out = cls()
        for f, (lo, hi) in d.items():
            if not float(lo) <= float(hi):
                raise SkillError(f"extremes of {f!r}: lo {lo!r} > hi {hi!r}")
            key = tuple(f.split("/", 1)) if "/" in f else f
            out._lo[key], out._hi[key] = float(lo), float(hi)
        return out


def _contributions(e: ErrorFunction, lo: float, hi: float, tolerance: float,
                   relative: bool | str = False) -> tuple[float, float]:
    """(success, abort) contribution of one error function for its feature's range [lo, hi];
    `relative` True or "value": a "decrease" towards an extreme that is not 0 succeeds within
    tolerance x that value; "extreme": only where that extreme stands clear of 0, farther from
    it than the range's share t (see `thresholds`)."""
    t = tolerance * (hi - lo)
    if e.control == "keep":
        # The best value v_i - delta depends on the reference; 0 error is reachable, the largest
        # error within the range is its width.
        return t, (hi - lo) - t
    near = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))  # smallest |v| in the range
    far = max(abs(lo), abs(hi))  # largest |v|, at an end of the range
    if e.control == "decrease":
        of_value = near > t if relative == "extreme" else bool(relative) and near > 0.0
        return near + (tolerance * near if of_value else t), far - t
    return 1.0 / (far - t), 1.0 / max(near + t, INCREASE_FLOOR)  # increase


def success_levels(skill: Skill | BoundSkill, extremes: Extremes,
                   tolerance: float, relative: bool | str = False) -> tuple[float, ...]:
    """Each error function's success contribution to C_s (see `thresholds`): with
    `skill.success = "each"` a skill succeeds when every error is at or below its own level."""
    s = skill.skill if isinstance(skill, BoundSkill) else skill
    objs = skill.objects if isinstance(skill, BoundSkill) else (None,) * len(s.errors)
    return tuple(_contributions(e, *extremes.range(e.feature, obj), tolerance, relative)[0]
                 for e, obj in zip(s.errors, objs))


def thresholds(skill: Skill | BoundSkill, extremes: Extremes, tolerance: float,
               relative: bool | str = False) -> tuple[float, float]:
    """(C_s, C_a) of the progress function (Eq. 6.5) from the extremes of the skill's features.

    Our reading of "the values of W calculated from the error functions with extremal values for
    the extraction functions decreased and increased by a small tolerance": for each error
    function take the value of its feature in the seen range [lo, hi] that gives the lowest
    error (an end of the range, or 0 for |v| when 0 is inside) and the end that gives the
    highest; move each by t = tolerance * (hi - lo) towards the other, and evaluate the control
    function there. The lowest errors summed are C_s, the highest summed C_a. So "decrease" on
    angle in [-pi, pi] gives C_s = t, C_a = pi - t; on distance in [0.15, 5] C_s = 0.15 + t,
    C_a = 5 - t. For "keep" the best value depends on the reference (v_i - delta), so its
    contributions are C_s = t and C_a = (hi - lo) - t. With `relative` (`skill.tolerance_of =
    "value"`, ours) a "decrease" whose best value is an end of the range other than 0 succeeds
    within tolerance x that value instead ("extremal values ... increased by a small tolerance"
    read as a share of the value): the distance to an object in [0.275, 5.7] m then succeeds at
    0.28 m, not at 0.383 m, 4 cm outside the jaws (they take it at 0.34 m). With `relative =
    "extreme"` (`skill.tolerance_of = "extreme"`, ours) only where that value stands clear of 0,
    farther from it than t: the object's 0.275 m is (t = 0.11 m), a base's nearest 0.003 m is
    not, so a base approach keeps its range share instead of a level 0.06 mm from the centre,
    which no carry reaches. SkillError if a
    feature was not seen, its range is a point, or the tolerance is so large that C_s >= C_a.
    """
    if not (math.isfinite(tolerance) and 0.0 <= tolerance < 0.5):
        raise SkillError(f"tolerance must be in [0, 0.5), got {tolerance!r}")
    s = skill.skill if isinstance(skill, BoundSkill) else skill
    objs = skill.objects if isinstance(skill, BoundSkill) else (None,) * len(s.errors)
    c_s = c_a = 0.0
    for e, obj in zip(s.errors, objs):
        lo, hi = extremes.range(e.feature, obj)
        if not hi > lo:
            raise SkillError(f"feature {e.feature!r} only took the value {lo!r}; "
                             "explore further before calibrating")
        good, bad = _contributions(e, lo, hi, tolerance, relative)
        c_s += good
        c_a += bad
    if not c_s < c_a:
        raise SkillError(f"tolerance {tolerance!r} leaves C_s={c_s:.6g} >= C_a={c_a:.6g} for "
                         f"{s.name!r}; use a smaller tolerance")
    return c_s, c_a
