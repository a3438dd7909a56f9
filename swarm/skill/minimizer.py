"""Error minimizer (§6.2.3, Eq. 6.9-6.13): the motor command with the least expected next error.

The caller builds the objective: the sub-model m'_best of the best prediction models (Eq. 6.11)
with the perception I_c(t) fixed (Eq. 6.9-6.10), composed with the skill's error functions
(Eq. 6.12) and summed (Eq. 6.13). Here it is a vectorised `expected_error(M) -> e`, M of shape
(k, n_act), e of shape (k,). The minimizer then follows the thesis' two stages, "a coarse grid is
projected into the low-level actuator space" and "starting with M_coarse(t), COBYLA is used ...
with a timeout in order to timely deliver an actuator command", with one stage added between
them and one condition put on the last:

1. coarse grid: `grid` points per actuator over the box, plus the optional `start` (e.g. last
   tick's command), in one call of `expected_error`;
2. fine grid (our addition): `fine` points per actuator at `fine_spacing` of the coarse spacing
   around the best coarse point, less those on the coarse grid, again in one call. Why:
   scipy 1.17's COBYLA is the pure-Python PRIMA port and costs ~0.5 ms per function call
   whatever the objective (PRIMA's own bookkeeping; one call of a 300-centre RBF costs ~15 us),
   and it needs n + 2 calls before its first trust-region step, so even the smallest COBYLA run
   adds 1.5-2 ms to the grids, and one with 3 trust-region steps ~3.5 ms, against a 2 ms
   per-tick median we allow for everything, while 40 more grid points cost one vectorised model
   call (~0.2 ms). The fine grid covers one coarse cell on each side
   of the coarse winner, which is where a smooth minimum lies;
3. COBYLA (the thesis' stage) from the best point so far, `rhobeg` = the fine spacing, stopped
   after `cobyla_maxiter` new evaluations or when `deadline()` turns True. Its initial simplex
   x0 + rhobeg e_i lies on the fine grid, so those values are looked up, not re-evaluated.
   It runs only when the fine grid lowered the error by at least `cobyla_gain` (relative): a
   fine grid that found nothing better than the coarse winner says the minimum is within a
   third of a cell of it already. `cobyla_gain = 0` runs it every tick (the thesis),
   `cobyla_maxiter = 0` never.

What the defaults buy, measured with the bench workload of swarm/skill/bench.py (two RBF
models, 2 actuators; 600 ticks over seeds 0-2, every variant on the same states; CPU time per
tick via time.process_time, as the 2-core machine was shared with other runs; wall-clock
figures taken while it was quieter were within ~15 % of these):

| variant                                     | median ms | p99 ms | gap p95 | COBYLA ran |
|---------------------------------------------|-----------|--------|---------|------------|
| coarse grid only                            | 0.48      | 1.1    | 1.19 %  | 0 %        |
| coarse + fine grid                          | 0.72      | 1.7    | 0.57 %  | 0 %        |
| defaults: + COBYLA cap 3 if gain >= 0.1 %   | 0.73      | 7.5    | 0.54 %  | 21 %       |
| coarse + fine + COBYLA cap 3, every tick    | 4.2       | 8.2    | 0.36 %  | 100 %      |
| coarse + fine + COBYLA cap 10, every tick   | 9.5       | 18.4   | 0.16 %  | 100 %      |
| thesis: coarse + COBYLA cap 10, every tick  | 8.6       | 16.6   | 0.38 %  | 100 %      |

(gap: relative excess of the expected error over the best `unbounded` found; every variant was
within 5 % on every tick.) COBYLA on every tick cannot meet a 2 ms median here, while the two
grids alone come within 1 %; the conditional COBYLA keeps the thesis' stage for the ticks where
the fine grid says there is still something to gain, and its p99 is the price of one such run.
For the thesis' own schedule pass fine=0, cobyla_gain=0 and a large cap, with a deadline.

The layer reads no clock: the timeout is a `deadline` callable handed in by the robot in realtime
mode, checked before every stage after the coarse grid and at every call COBYLA makes (so it is
overrun by at most one PRIMA iteration, ~0.5 ms, or by the coarse grid). With
`deadline=None` the budget is the evaluation cap alone, so lockstep runs are reproducible.
Non-finite expected errors (NaN, inf) are ignored; if every candidate is invalid, the start (or
the box centre) is returned with stage "fallback". A command is always returned, always inside
the box, and the best one seen in any stage.

`unbounded` is the reference the benchmark compares against: a dense grid, then COBYLA to
convergence (large evaluation cap, tight tolerance) from several starts, no deadline.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from scipy.optimize import minimize as scipy_minimize

from swarm.params import Invalid, Params, derive, inherit, param
from swarm.skill.config import SkillConfig

ExpectedError = Callable[[np.ndarray], np.ndarray]
Stage = Literal["grid", "fine", "cobyla", "fallback"]


@dataclasses.dataclass(frozen=True)
class MinimizerParams(Params, key="skill"):
    """Search space and budget of the error minimizer (§6.2.3); `grid` and `cobyla_maxiter` are a
    robot's `SkillConfig` fields (declared there, `inherit`), the rest is fixed (`from_config`)."""

    bounds: tuple[tuple[float, float], ...] = param(((-1.0, 1.0), (-1.0, 1.0)))
    """(low, high) per actuator; default forward speed and turn rate as fractions of the robot's limits."""
    grid: int = inherit(SkillConfig, "grid")
    """Points per actuator of the coarse grid (stage 1); 11 puts one on 0 and one every 0.2."""
    fine: int = param(7, lo=0)
    """Points per actuator of the local fine grid around the coarse winner (stage 2); 0 or 1: no stage."""
    fine_spacing: float = param(1.0 / 3.0, gt=0.0)
    """Spacing of the fine grid as a fraction of the coarse spacing (7 points at 1/3: one cell each side)."""
    cobyla_maxiter: int = inherit(SkillConfig, "cobyla_maxiter")
    """Cap on the new evaluations COBYLA may spend (stage 3; looked-up points are free); 0: no COBYLA."""
    cobyla_gain: float = param(0.001, lo=0.0)
    """Run COBYLA only if the fine grid lowered the error by at least this fraction; 0: always."""
    rhobeg: float | None = param(None)
    """COBYLA's initial trust-region radius; None: the fine-grid spacing."""
    tol: float = param(1e-4)
    """COBYLA's final trust-region radius (scipy's `tol`)."""

    def check(self) -> None:
        if not self.bounds or any(not b[0] < b[1] for b in self.bounds):
            raise Invalid("bounds", f"{self.bounds!r}; give (low, high) pairs with low < high")

    @classmethod
    def from_config(cls, config: SkillConfig, n_actuators: int) -> MinimizerParams:
        """The minimizer of a robot's skill config, over `n_actuators` commands in [-1, 1] each."""
        return derive(cls, config, bounds=((-1.0, 1.0),) * n_actuators)


@dataclasses.dataclass(frozen=True)
class Result:
    """The answer of one minimisation."""

    motor: np.ndarray
    """The command M(t) (Eq. 6.13), inside the bounds."""
    expected_error: float
    """Its summed expected next error (inf for stage "fallback")."""
    evaluations: int
    """Candidate rows passed to `expected_error`, all stages together."""
    stage: Stage
    """Which stage found `motor`; "fallback": no candidate had a finite error."""
    stopped_by_deadline: bool
    """Whether `deadline()` cut the search short."""
    cobyla_evaluations: int = 0
    """How many of `evaluations` COBYLA spent (0: stage 3 did not run)."""

    @property
    def valid(self) -> bool:
        """Whether `motor` was chosen by its expected error rather than by fallback."""
        return self.stage != "fallback"


class _Stop(Exception):
    """Raised from inside COBYLA's objective: budget or deadline reached."""


class _Best:
    """Best finite (motor, error) seen so far and the evaluation count."""

    def __init__(self) -> None:
        self.motor: np.ndarray | None = None
        self.error = math.inf
        self.stage: Stage = "fallback"
        self.evaluations = 0

    def offer(self, expected_error: ExpectedError, candidates: np.ndarray, stage: Stage) -> np.ndarray:
        """Evaluate candidates (k, n) in one call, keep the best finite one; returns the errors."""
        e = np.asarray(expected_error(candidates), dtype=float).reshape(-1)
        if e.shape[0] != candidates.shape[0]:
            raise ValueError(f"expected_error returned {e.shape[0]} values "
                             f"for {candidates.shape[0]} candidates")
        self.evaluations += len(e)
        e = np.where(np.isfinite(e), e, math.inf)
        if len(e):
            i = int(np.argmin(e))
            if e[i] < self.error:
                self.motor, self.error, self.stage = candidates[i].copy(), float(e[i]), stage
        return e


def _box(bounds: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(bounds, dtype=float)
    return b[:, 0], b[:, 1]


def box_grid(bounds: tuple[tuple[float, float], ...], points: int) -> np.ndarray:
    """The full grid with `points` per actuator over the box, shape (points^n, n)."""
    axes = [np.linspace(lo, hi, points) for lo, hi in bounds]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(bounds))


def _local_grid(centre: np.ndarray, spacing: np.ndarray, points: int,
                lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """`points` per actuator at `spacing` around centre, clipped into the box, duplicates dropped."""
    offsets = (np.arange(points) - (points - 1) / 2)
    axes = [np.clip(c + offsets * s, a, b) for c, s, a, b in zip(centre, spacing, lo, hi)]
    axes = [np.unique(a) for a in axes]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(centre))


def _cobyla(expected_error: ExpectedError, best: _Best, lo: np.ndarray, hi: np.ndarray,
            rhobeg: float, tol: float, cap: int, deadline: Callable[[], bool] | None,
            stage: Stage, known: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[bool, int]:
    """COBYLA from best.motor in the box; updates `best`; returns (stopped by deadline, evaluations).

    The box is handled by evaluating at clip(x) (COBYLA sees the error flat outside the box)
    rather than by `bounds=`: every evaluation is of a valid command and it is a little faster
    (bench workload, 3 / 10 COBYLA evaluations: 3.7 / 8.4 ms against 4.0 / 9.0 ms per tick, same
    gaps). Linear constraints were slower still, and a penalty on the distance outside the box
    puts a kink on the boundary on which COBYLA stalls (see
    test_linear_model_minimiser_on_the_boundary).

    Points already evaluated (`known`: candidates and their errors, e.g. the fine grid, plus x0)
    are answered from there and not counted: COBYLA starts by sampling x0 and x0 + rhobeg e_i,
    which with rhobeg = the fine spacing are fine-grid points, so the cap is spent on
    trust-region steps. The cap and the deadline are enforced in the objective, so COBYLA is
    stopped before an evaluation, never after it; the deadline is checked at every call, looked
    up or not, since PRIMA's own work between calls (~0.5 ms) is most of the cost.
    """
    assert best.motor is not None
    x0 = best.motor.copy()
    pts = x0[None, :] if known is None else np.vstack([x0[None, :], known[0]])
    errs = np.array([best.error]) if known is None else np.concatenate([[best.error], known[1]])
    used = 0
    by_deadline = False
    bad = 1e3 * max(abs(best.error), 1.0)  # what COBYLA sees for a non-finite expected error

    def objective(x: np.ndarray) -> float:
        nonlocal used, by_deadline
        xc = np.clip(x, lo, hi)
        if deadline is not None and deadline():  # also before look-ups: PRIMA's steps cost too
            by_deadline = True
            raise _Stop
        hit = np.flatnonzero(np.max(np.abs(pts - xc), axis=1) <= 1e-12)
        if len(hit):
            e = float(errs[hit[0]])
        else:
            if used >= cap:
                raise _Stop
            used += 1
            e = float(best.offer(expected_error, xc[None, :], stage)[0])
        return e if math.isfinite(e) else bad

    n = len(x0)
    try:
        # PRIMA wants at least n + 2; x0 and the n simplex points may come from `known`.
        scipy_minimize(objective, x0, method="COBYLA",
                       options={"maxiter": max(cap + n + 1, n + 2), "rhobeg": rhobeg, "tol": tol})
    except _Stop:
        pass
    return by_deadline, used


class ErrorMinimizer:
    """Coarse grid, fine grid, then COBYLA under a budget (§6.2.3); see the module docstring."""

    def __init__(self, params: MinimizerParams | None = None) -> None:
        self.params = params or MinimizerParams()
        self._lo, self._hi = _box(self.params.bounds)
        self._grid = box_grid(self.params.bounds, self.params.grid)
        self._coarse_spacing = (self._hi - self._lo) / (self.params.grid - 1)
        self._fine_spacing = self._coarse_spacing * self.params.fine_spacing

    @property
    def n_actuators(self) -> int:
        """Length of a motor command, one entry per actuator (§6.1.3)."""
        return len(self.params.bounds)

    def minimize(self, expected_error: ExpectedError, *, deadline: Callable[[], bool] | None = None,
                 start: np.ndarray | None = None) -> Result:
        """M(t) = argmin_M sum_k e_k^M(t+1) (Eq. 6.13) over the box, within the budget.

        `expected_error` maps candidates (k, n_act) to the summed expected next error (k,);
        `start` (e.g. the last command) is tried along with the coarse grid; `deadline()`
        True stops the search after the coarse grid at the earliest.
        """
        p = self.params
        lo, hi = self._lo, self._hi
        best = _Best()
        candidates = self._grid
        start_c = None
        if start is not None:
            start_c = np.clip(np.asarray(start, dtype=float).reshape(self.n_actuators), lo, hi)
            candidates = np.vstack([start_c[None, :], candidates])
        coarse_errors = best.offer(expected_error, candidates, "grid")
        if best.motor is None:
            centre = start_c if start_c is not None else (lo + hi) / 2
            return Result(centre.copy(), math.inf, best.evaluations, "fallback", False)

        def done() -> bool:
            return deadline is not None and deadline()

        if p.fine > 1:
            if done():
                return self._result(best, True)
            coarse_error = best.error
            fine = _local_grid(best.motor, self._fine_spacing, p.fine, lo, hi)
            steps = (fine - lo) / self._coarse_spacing
            fine = fine[~np.all(np.abs(steps - np.round(steps)) < 1e-9, axis=1)]  # not twice
            known = (np.vstack([candidates, fine]),
                     np.concatenate([coarse_errors, best.offer(expected_error, fine, "fine")]))
            gain = (coarse_error - best.error) / max(abs(coarse_error), 1e-12)
        else:
            known, gain = None, math.inf
        by_deadline, used = False, 0
        if p.cobyla_maxiter > 0 and gain >= p.cobyla_gain:
            if done():
                return self._result(best, True)
            rhobeg = p.rhobeg if p.rhobeg is not None else float(np.min(self._fine_spacing))
            by_deadline, used = _cobyla(expected_error, best, lo, hi, rhobeg, p.tol, p.cobyla_maxiter,
                                        deadline, "cobyla", known)
        return self._result(best, by_deadline, used)

    def _result(self, best: _Best, by_deadline: bool, cobyla_evaluations: int = 0) -> Result:
        assert best.motor is not None
        return Result(np.clip(best.motor, self._lo, self._hi), best.error, best.evaluations,
                      best.stage, by_deadline, cobyla_evaluations)


def unbounded(expected_error: ExpectedError, x0: np.ndarray | None = None, *,
              bounds: tuple[tuple[float, float], ...] = ((-1.0, 1.0), (-1.0, 1.0)),
              grid_points: int = 41, starts: int = 3, maxiter: int = 500, tol: float = 1e-8) -> Result:
    """Reference optimum without a time budget: dense grid, then COBYLA to convergence.

    COBYLA (cap `maxiter`, final radius `tol`) runs from the `starts` best points of a
    `grid_points`^n grid and from `x0` if given (e.g. the budgeted answer, so the reference is
    never worse than it). Inside the same box as the budgeted search.
    """
    lo, hi = _box(bounds)
    best = _Best()
    g = box_grid(bounds, grid_points)
    e = best.offer(expected_error, g, "grid")
    if best.motor is None:
        centre = np.clip(np.asarray(x0, dtype=float), lo, hi) if x0 is not None else (lo + hi) / 2
        return Result(centre, math.inf, best.evaluations, "fallback", False)
    order = np.argsort(e, kind="stable")[:starts]
    inits = [g[i] for i in order if math.isfinite(e[i])]
    if x0 is not None:
        x0c = np.clip(np.asarray(x0, dtype=float).reshape(len(bounds)), lo, hi)
        best.offer(expected_error, x0c[None, :], "grid")
        inits.append(x0c)
    rhobeg = float(np.min(hi - lo)) / (grid_points - 1)
    spent = 0
    for init in inits:
        local = _Best()
        local.offer(expected_error, np.asarray(init)[None, :], "grid")
        if local.motor is None:
            continue
        spent += _cobyla(expected_error, local, lo, hi, rhobeg, tol, maxiter, None, "cobyla")[1]
        best.evaluations += local.evaluations
        if local.error < best.error:
            best.motor, best.error, best.stage = local.motor, local.error, local.stage
    return Result(np.clip(best.motor, lo, hi), best.error, best.evaluations, best.stage, False, spent)
