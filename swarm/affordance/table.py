"""Affordance tables (§9.4, Eq. 9.3, 9.5): what a robot has seen objects offer to each robot.

T^m = union over robots l of T^m_l, T^m_l = {(Lambda_j, o, Valid_j(I_m(t), o, R_l))} (Eq. 9.3):
robot m's record of which affordance each object offered to robot l (itself included), T, F or
⊥ (Eq. 9.2). Restructured per object (Eq. 9.5) it is the data of l's affordance network: one
row per object, one column per affordance, 1 / 0 / nan.

Ours where the thesis is silent: a later definite result (T or F) replaces an earlier one (the
object, the robot or the perception may have changed; the network absorbs the noise), and ⊥
never overwrites a definite result — it is counted (`unknown`) as a test that was tried and
could not decide, and an object with only ⊥ results has no row (it would add a row of nothing
but missing values to the network's data).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

AFFORDANCES = ("seizable", "liftable", "pushable", "pullable")
"""Lambda of §9.7.1.2, in the thesis' order Lambda_1 ... Lambda_4."""


class AffordanceTable:
    """T^m: (robot, object, affordance) -> True / False / None (⊥)."""

    def __init__(self, affordances: Sequence[str] = AFFORDANCES) -> None:
        self.affordances = tuple(affordances)
        self._col = {a: i for i, a in enumerate(self.affordances)}
        self._rows: dict[str, dict[int, np.ndarray]] = {}
        self._unknown: dict[tuple[str, int, str], int] = {}
        """How often each test came out ⊥ (the rows cannot tell ⊥ from never tested)."""

    def record(self, robot: str, obj: int, affordance: str, valid: bool | None) -> None:
        """One result of Valid_j (Eq. 9.2) for `robot` and object `obj`."""
        if affordance not in self._col:
            raise ValueError(f"unknown affordance {affordance!r}; known: {', '.join(self.affordances)}")
        if valid is None:  # ⊥ keeps a definite result and makes no row (module docstring)
            key = (robot, int(obj), affordance)
            self._unknown[key] = self._unknown.get(key, 0) + 1
            return
        row = self._rows.setdefault(robot, {}).setdefault(int(obj), np.full(len(self.affordances), np.nan))
        row[self._col[affordance]] = 1.0 if valid else 0.0

    def robots(self) -> list[str]:
        """Robots with at least one definite result."""
        return sorted(self._rows)

    def rows(self, robot: str, objects: Iterable[int] | None = None) -> tuple[list[int], np.ndarray]:
        """T^m_l' of Eq. 9.5: the objects recorded for `robot` (or those of `objects` that are) and
        their rows (n, p) of 1 / 0 / nan."""
        mine = self._rows.get(robot, {})
        ids = sorted(mine) if objects is None else sorted(int(o) for o in objects if int(o) in mine)
        data = np.array([mine[o] for o in ids], dtype=float).reshape(len(ids), len(self.affordances))
        return ids, data

    def unknown(self, robot: str) -> dict[tuple[int, str], int]:
        """(object, affordance) -> how often its test came out ⊥ for `robot`."""
        return {(o, a): n for (r, o, a), n in self._unknown.items() if r == robot}

    def explored(self, robot: str, objects: Iterable[int] | None = None) -> int:
        """|T^m_l| as Eq. 9.33/9.34 use it: objects with at least one definite result."""
        _, data = self.rows(robot, objects)
        return int((~np.isnan(data)).any(axis=1).sum())

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the knowledge checkpoint (⊥ and untested both as None)."""
        return {"affordances": list(self.affordances),
                "rows": {r: {str(o): [None if np.isnan(v) else float(v) for v in row]
                             for o, row in objs.items()} for r, objs in self._rows.items()},
                "unknown": [[r, o, a, n] for (r, o, a), n in sorted(self._unknown.items())]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> AffordanceTable:
        t = cls(data["affordances"])
        for r, objs in data["rows"].items():
            t._rows[r] = {int(o): np.array([np.nan if v is None else float(v) for v in row])
                          for o, row in objs.items()}
        t._unknown = {(r, int(o), a): int(n) for r, o, a, n in data.get("unknown", [])}
        return t
