"""Skill manager (§6.2.1): skill generation, ranking by interestingness (Eq. 6.6), reliability
(§6.2.1.3) and binding of skills to objects (Eq. 6.7).

The manager proposes every skill the skill language allows (§6.2.1.1: "explore all possible
skill definitions"), ranks them by the interestingness events seen on the features they control
while the robot babbles (§6.2.1.2), hands out the highest ranked one for training, and declares
a skill reliable after a number of consecutive successes (§6.2.1.3). A reliable skill is bound
to the visible objects to become actions of the strategy layer (Eq. 6.7).

Choices where the thesis is open:

- Generated skills are sets of distinct (feature, control) aspects, sizes 1..max_errors, in
  `itertools.combinations` order; a skill naming one error function twice, e.g. (decrease
  angle, decrease angle), is never generated (it is only meaningful bound to two objects, and
  then it is the Example 6.1 kind of skill that is defined by hand).
- Eq. 6.6's "≪" is a factor: Var(v_1..v_n) * interest_ratio < Var(v_1..v_{n+1}). Variances are
  population variances (ddof = 0). The condition is only tested once the window holds n values;
  non-finite values are ignored and leave the window as it was.
- An event on (id_o, id_p) raises ranking(s) by one for every candidate skill that has an error
  function on feature id_p (skills are unbound, so any object's feature counts), once per event
  even if s has two error functions on id_p.
- `max_attempts`: a skill not reliable after that many training attempts is given up, so that
  exploration ends even when some skill cannot be learned (ours). Outcomes recorded for a skill
  that is already reliable or given up change nothing.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm.params import Params, derive, inherit
from swarm.skill.config import SkillConfig, check_parts
from swarm.skill.functions import CONTROL_FUNCTIONS, BoundSkill, ErrorFunction, Skill, SkillError

SCHEMA_VERSION = 1
"""Version of the `SkillManager.to_dict` format."""

CONTROLS = tuple(CONTROL_FUNCTIONS)


@dataclass(frozen=True)
class ManagerParams(Params, key="skill"):
    """Parameters of the skill manager (§6.2.1): the fields of `SkillConfig` of the same name,
    declared there (defaults from §7.3, bounds); `from_config` takes them from a robot's config."""

    features: tuple[str, ...] = inherit(SkillConfig, "features")
    """Perceptual features ID_p the skills may control (§6.1.3; §7.3, Eq. 7.6: angle, distance)."""
    controls: tuple[str, ...] = inherit(SkillConfig, "controls")
    """Control functions of the generated skills (§6.3; §7.3 uses only "decrease", Eq. 7.5)."""
    max_errors: int = inherit(SkillConfig, "max_errors")
    """Largest number of error functions in a generated skill, N of Def. 6.4 (ours)."""
    interest_window: int = inherit(SkillConfig, "interest_window")
    """n of Eq. 6.6: past values of an (object, feature) a new value is compared with (ours)."""
    interest_ratio: float = inherit(SkillConfig, "interest_ratio")
    """Factor by which the variance must grow to count as "≪" in Eq. 6.6 (ours)."""
    reliable_after: int = inherit(SkillConfig, "reliable_after")
    """Consecutive successes after which a skill is reliable and notified (§6.2.1.3; ours)."""
    max_attempts: int = inherit(SkillConfig, "max_attempts")
    """Training attempts after which a skill that is not reliable is given up (ours)."""

    def check(self) -> None:
        check_parts(self)

    @classmethod
    def from_config(cls, config: SkillConfig) -> ManagerParams:
        """The manager's parameters of a robot's skill config."""
        return derive(cls, config)


def generate(params: ManagerParams) -> list[Skill]:
    """All skills of 1..max_errors distinct error functions from features x controls (§6.2.1.1).

    Order: by size, then `itertools.combinations` of the aspects in features-major order."""
    aspects = [ErrorFunction(f, c) for f in params.features for c in params.controls]
    return [Skill(combo) for n in range(1, min(params.max_errors, len(aspects)) + 1)
            for combo in itertools.combinations(aspects, n)]


class InterestTracker:
    """The interestingness events of Eq. 6.6 on each (object, feature) of the perception stream."""

    def __init__(self, window: int, ratio: float, features: Sequence[str] | None = None) -> None:
        if window < 2:
            raise SkillError(f"interest window must hold at least 2 values, got {window!r}")
        self.window = int(window)
        self.ratio = float(ratio)
        self.features = None if features is None else frozenset(features)
        self._buf: dict[tuple[str, str], np.ndarray] = {}  # ring of the last n values
        self._count: dict[tuple[str, str], int] = {}  # values seen (the ring is full at n)

    def update(self, percept: Mapping[tuple[str, str], float]) -> list[tuple[str, str]]:
        """Add one perception; the (object, feature) keys with an event (Eq. 6.6), sorted."""
        n = self.window
        events = []
        for key in sorted(percept):
            if self.features is not None and key[1] not in self.features:
                continue
            v = float(percept[key])
            if not np.isfinite(v):
                continue
            buf = self._buf.get(key)
            if buf is None:
                buf = self._buf[key] = np.empty(n)
                self._count[key] = 0
            k = self._count[key]
            if k >= n and self._interesting(buf, v):
                events.append(key)
            buf[k % n] = v
            self._count[key] = k + 1
        return events

    def _interesting(self, past: np.ndarray, v: float) -> bool:
        if v < past.min() or v > past.max():
            return True
        # Var of n+1 values from the n values' mean and variance, without copying the window.
        n = past.size
        mean, var = past.mean(), past.var()
        var_next = (n * var + n / (n + 1) * (v - mean) ** 2) / (n + 1)
        return bool(var * self.ratio < var_next)

    def values(self, key: tuple[str, str]) -> list[float]:
        """The window of `key`, oldest first (at most n values)."""
        if key not in self._buf:
            return []
        k, n = self._count[key], self.window
        buf = self._buf[key]
        if k < n:
            return buf[:k].tolist()
        i = k % n
        return np.concatenate([buf[i:], buf[:i]]).tolist()

    def to_dict(self) -> dict[str, Any]:
        """Plain data: [[object, feature, values seen, window oldest first], ...]."""
        return {"windows": [[o, p, self._count[(o, p)], self.values((o, p))] for o, p in sorted(self._buf)]}

    def restore(self, d: Mapping[str, Any]) -> None:
        """Take the windows of `to_dict` (same window length)."""
        self._buf.clear()
        self._count.clear()
        n = self.window
        for o, p, count, values in d.get("windows", []):
            values = [float(x) for x in values]
            if len(values) != min(int(count), n):
                raise SkillError(f"interest window of ({o!r}, {p!r}) holds {len(values)} values "
                                 f"for {count} seen with n = {n}")
            buf = np.empty(n)
            if count < n:
                buf[:count] = values
            else:  # put the oldest at the ring position the next value overwrites
                i = int(count) % n
                buf[i:] = values[: n - i]
                buf[:i] = values[n - i:]
            self._buf[(o, p)] = buf
            self._count[(o, p)] = int(count)


class SkillManager:
    """Generates, ranks, tracks and binds skills (§6.2.1)."""

    def __init__(self, params: ManagerParams | None = None) -> None:
        self.params = params or ManagerParams()
        self.candidates: list[Skill] = generate(self.params)
        """Every generated skill, in generation order."""
        self.ranking: dict[Skill, int] = dict.fromkeys(self.candidates, 0)
        """ranking(s) of §6.2.1.2: interestingness events on the features s controls."""
        self.tracker = InterestTracker(self.params.interest_window, self.params.interest_ratio,
                                       self.params.features)
        self._by_feature = {f: [s for s in self.candidates if f in s.features] for f in self.params.features}
        self._attempts: dict[Skill, int] = dict.fromkeys(self.candidates, 0)
        self._streak: dict[Skill, int] = dict.fromkeys(self.candidates, 0)
        self._reliable: list[Skill] = []
        self._given_up: list[Skill] = []

    # --- ranking (§6.2.1.2) ---

    def observe(self, percept: Mapping[tuple[str, str], float]) -> None:
        """Feed one perception; each Eq. 6.6 event raises the ranking of the skills on its feature."""
        for _, feature in self.tracker.update(percept):
            for s in self._by_feature.get(feature, ()):
                self.ranking[s] += 1

    def next_to_train(self) -> Skill | None:
        """The highest ranked skill neither reliable nor given up (ties: generation order)."""
        best: Skill | None = None
        for s in self.candidates:
            if self._in_training(s) and (best is None or self.ranking[s] > self.ranking[best]):
                best = s
        return best

    # --- reliability (§6.2.1.3) ---

    def _in_training(self, s: Skill) -> bool:
        return s not in self._reliable and s not in self._given_up

    def _known(self, skill: Skill) -> Skill:
        if skill not in self.ranking:
            raise SkillError(f"{getattr(skill, 'name', skill)!r} is not a candidate skill of this manager")
        return skill

    def record(self, skill: Skill, success: bool) -> bool:
        """Count one training attempt of `skill`; True when it has just become reliable."""
        s = self._known(skill)
        if not self._in_training(s):
            return False
        self._attempts[s] += 1
        self._streak[s] = self._streak[s] + 1 if success else 0
        if self._streak[s] >= self.params.reliable_after:
            self._reliable.append(s)
            return True
        if self._attempts[s] >= self.params.max_attempts:
            self._given_up.append(s)
        return False

    def attempts(self, skill: Skill) -> int:
        """Training attempts recorded for `skill`."""
        return self._attempts[self._known(skill)]

    def streak(self, skill: Skill) -> int:
        """Consecutive successes of `skill` up to its last attempt."""
        return self._streak[self._known(skill)]

    @property
    def reliable(self) -> list[Skill]:
        """Reliable skills, in the order they became reliable."""
        return list(self._reliable)

    @property
    def given_up(self) -> list[Skill]:
        """Skills given up after max_attempts, in that order."""
        return list(self._given_up)

    def exhausted(self) -> bool:
        """Whether every candidate is reliable or given up (nothing left to train)."""
        return len(self._reliable) + len(self._given_up) == len(self.candidates)

    # --- binding (Eq. 6.7) ---

    @staticmethod
    def bind(skill: Skill, objects: Sequence[str]) -> list[BoundSkill]:
        """The actions of Eq. 6.7: every (o^1..o^N) in O^N with pairwise distinct (f_e^i, o^i).

        O is `objects` without repeats, in the given order; allocations in `itertools.product`
        order."""
        objs = list(dict.fromkeys(objects))
        out = []
        for alloc in itertools.product(objs, repeat=len(skill.errors)):
            pairs = list(zip(skill.errors, alloc))
            if len(set(pairs)) == len(pairs):
                out.append(BoundSkill(skill, alloc))
        return out

    # --- state ---

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, dicts, str, int, float) for a checkpoint; `from_dict` inverts it."""
        index = {s: i for i, s in enumerate(self.candidates)}
        return {
            "version": SCHEMA_VERSION,
            "params": self.params.to_dict(),
            "skills": [{**s.to_dict(), "ranking": self.ranking[s], "attempts": self._attempts[s],
                        "streak": self._streak[s]} for s in self.candidates],
            "reliable": [index[s] for s in self._reliable],
            "given_up": [index[s] for s in self._given_up],
            "tracker": self.tracker.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SkillManager:
        """The manager `to_dict` wrote; SkillError if it does not fit (version, skills)."""
        if not isinstance(d, Mapping):
            raise SkillError(f"skill manager state must be a table, got {type(d).__name__}")
        if d.get("version") != SCHEMA_VERSION:
            raise SkillError(f"skill manager state: version {d.get('version')!r} is not supported; "
                             f"this code reads version {SCHEMA_VERSION}")
        m = cls(ManagerParams.from_dict(d["params"]))
        skills = [Skill.from_dict(x) for x in d["skills"]]
        if skills != m.candidates:
            raise SkillError("skill manager state: its skills are not those its params generate")
        for s, x in zip(skills, d["skills"]):
            m.ranking[s] = int(x["ranking"])
            m._attempts[s], m._streak[s] = int(x["attempts"]), int(x["streak"])
        m._reliable = [m.candidates[i] for i in d["reliable"]]
        m._given_up = [m.candidates[i] for i in d["given_up"]]
        m.tracker.restore(d["tracker"])
        return m
