"""The error minimizer (§6.2.3): finds the minimiser, keeps to its budget, survives bad models.

No timing here: what the stages cost is measured by swarm/skill/bench.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.errors import ConfigError
from swarm.skill.minimizer import ErrorMinimizer, MinimizerParams, Result, box_grid, unbounded


class Recorder:
    """Wraps an expected-error function, counts the rows it is asked for and keeps every answer."""

    def __init__(self, f):
        self.f = f
        self.rows = 0
        self.seen: list[tuple[np.ndarray, np.ndarray]] = []

    def __call__(self, m: np.ndarray) -> np.ndarray:
        assert m.ndim == 2 and m.shape[1] == 2
        e = self.f(m)
        self.rows += len(m)
        self.seen.append((m.copy(), np.asarray(e, dtype=float)))
        return e


def linear(a, b):
    """Sum over two features of |a + B.M| (Eq. 6.1 on a linear prediction model)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return lambda m: np.abs(a + m @ b.T).sum(axis=1)


def inside_box(result: Result, params: MinimizerParams) -> bool:
    lo, hi = np.asarray(params.bounds).T
    return bool(np.all(result.motor >= lo) and np.all(result.motor <= hi))


B = np.array([[1.0, 0.5], [-0.3, 1.2]])
M_STAR = np.array([0.237, -0.418])  # on no grid point


@pytest.mark.parametrize("params, tol", [
    (MinimizerParams(), 0.05),  # defaults: grid + fine grid + capped COBYLA
    (MinimizerParams(cobyla_maxiter=200, cobyla_gain=0.0, tol=1e-7), 1e-3),
])
def test_linear_model_interior_minimiser(params, tol):
    f = linear(-B @ M_STAR, B)
    r = ErrorMinimizer(params).minimize(f)
    assert np.max(np.abs(r.motor - M_STAR)) <= tol
    assert r.expected_error == pytest.approx(float(f(r.motor[None, :])[0]))
    assert r.valid and inside_box(r, params)


@pytest.mark.parametrize("params, tol", [
    (MinimizerParams(), 0.05),
    (MinimizerParams(cobyla_maxiter=200, cobyla_gain=0.0, tol=1e-7), 1e-3),
])
def test_linear_model_minimiser_on_the_boundary(params, tol):
    # |2 (M1 - 1.6)| + |M2 - 0.3|: unconstrained at (1.6, 0.3), in the box at (1, 0.3).
    f = linear([-3.2, -0.3], np.diag([2.0, 1.0]))
    r = ErrorMinimizer(params).minimize(f, start=np.array([0.0, 0.0]))
    assert r.motor[0] == 1.0
    assert abs(r.motor[1] - 0.3) <= tol
    assert inside_box(r, params)


def test_smooth_problem_is_within_5_percent_of_the_unbounded_optimum():
    rng = np.random.default_rng(3)
    minimizer = ErrorMinimizer()
    for _ in range(20):
        c, w = rng.uniform(-1.3, 1.3, 2), rng.uniform(0.5, 3.0, 2)
        f = lambda m, c=c, w=w: 0.5 + (w * (m - c) ** 2).sum(axis=1) + 0.2 * np.sin(3 * m[:, 0])  # noqa: E731
        r = minimizer.minimize(f)
        ref = unbounded(f, r.motor)
        assert ref.expected_error <= r.expected_error + 1e-12
        assert r.expected_error <= 1.05 * ref.expected_error


def test_start_is_a_candidate():
    f = linear(-B @ M_STAR, B)
    r = ErrorMinimizer(MinimizerParams(fine=0, cobyla_maxiter=0)).minimize(f, start=M_STAR)
    assert r.stage == "grid" and np.array_equal(r.motor, M_STAR) and r.expected_error == pytest.approx(0.0)


def test_deadline_already_passed_still_answers_from_the_grid():
    params = MinimizerParams()
    f = Recorder(linear(-B @ M_STAR, B))
    r = ErrorMinimizer(params).minimize(f, deadline=lambda: True, start=np.zeros(2))
    assert r.stage == "grid" and r.stopped_by_deadline
    assert r.evaluations == f.rows == params.grid**2 + 1
    g = box_grid(params.bounds, params.grid)
    best = g[np.argmin(f.f(g))]
    assert np.array_equal(r.motor, best) and inside_box(r, params)


@pytest.mark.parametrize("cap", [0, 1, 3, 10])
def test_evaluations_never_exceed_grid_plus_fine_plus_cap(cap):
    params = MinimizerParams(cobyla_maxiter=cap, cobyla_gain=0.0)
    rng = np.random.default_rng(cap)
    minimizer = ErrorMinimizer(params)
    for _ in range(10):
        f = Recorder(linear(rng.normal(0, 1, 2), rng.normal(0, 1, (2, 2))))
        r = minimizer.minimize(f, start=rng.uniform(-1, 1, 2))
        assert r.evaluations == f.rows
        assert r.evaluations <= params.grid**2 + 1 + params.fine**2 + cap
        assert r.cobyla_evaluations <= cap
        assert not r.stopped_by_deadline


def test_deadline_during_cobyla_keeps_the_best_point_seen():
    calls = []

    def deadline() -> bool:  # checked before the fine grid, before COBYLA, at every COBYLA call
        calls.append(1)
        return len(calls) > 8

    params = MinimizerParams(cobyla_maxiter=50, cobyla_gain=0.0)
    f = Recorder(lambda m: np.abs(m[:, 0] - 0.123) + np.abs(m[:, 1] + 0.456) ** 1.5)
    r = ErrorMinimizer(params).minimize(f, deadline=deadline)
    assert r.stopped_by_deadline and 0 < r.cobyla_evaluations < 50
    m = np.vstack([s[0] for s in f.seen])
    e = np.concatenate([s[1] for s in f.seen])
    assert r.expected_error == e.min()
    assert np.array_equal(r.motor, m[np.argmin(e)])


def test_nan_candidates_are_ignored():
    # The true minimiser (0.5, 0.5) is where the model answers NaN; the best valid one is at v <= 0.
    base = linear([-0.5, -0.5], np.eye(2))

    def f(m: np.ndarray) -> np.ndarray:
        e = base(m)
        e[m[:, 0] > 0] = np.nan
        e[m[:, 1] < -0.9] = np.inf
        return e

    r = ErrorMinimizer(MinimizerParams(cobyla_gain=0.0)).minimize(f)
    assert r.valid and math.isfinite(r.expected_error)
    assert r.motor[0] <= 0.0 and abs(r.motor[0]) < 0.05 and abs(r.motor[1] - 0.5) < 0.05


def test_all_invalid_returns_start_or_centre():
    f = Recorder(lambda m: np.full(len(m), np.nan))
    minimizer = ErrorMinimizer()
    r = minimizer.minimize(f, start=np.array([0.3, 5.0]))
    assert r.stage == "fallback" and not r.valid and r.expected_error == math.inf
    assert np.array_equal(r.motor, [0.3, 1.0])  # clipped into the box
    assert r.evaluations == f.rows > 0
    r = minimizer.minimize(f)
    assert r.stage == "fallback" and np.array_equal(r.motor, [0.0, 0.0])
    r = unbounded(f)
    assert r.stage == "fallback" and np.array_equal(r.motor, [0.0, 0.0])


def test_lockstep_runs_are_reproducible():
    f = lambda m: np.abs(np.sin(3 * m[:, 0]) + m[:, 1] ** 2 - 0.2) + 0.1 * m[:, 1]  # noqa: E731
    a = ErrorMinimizer().minimize(f, start=np.array([0.1, 0.2]))
    b = ErrorMinimizer().minimize(f, start=np.array([0.1, 0.2]))
    assert np.array_equal(a.motor, b.motor) and a.expected_error == b.expected_error
    assert a.evaluations == b.evaluations and a.stage == b.stage


def test_other_actuator_counts_and_bounds():
    params = MinimizerParams(bounds=((0.0, 2.0), (-1.0, 1.0), (-0.5, 0.5)), grid=5, fine=3)
    target = np.array([1.3, -0.2, 0.7])  # last coordinate outside its bounds
    r = ErrorMinimizer(params).minimize(lambda m: ((m - target) ** 2).sum(axis=1))
    assert r.motor.shape == (3,) and inside_box(r, params)
    assert np.allclose(r.motor, [1.3, -0.2, 0.5], atol=0.1)


def test_bad_model_output_and_bad_params_are_errors():
    with pytest.raises(ValueError, match="values"):
        ErrorMinimizer().minimize(lambda m: np.zeros(3))
    with pytest.raises(ConfigError, match="skill.bounds"):
        MinimizerParams(bounds=((1.0, -1.0),))
    with pytest.raises(ConfigError, match="skill.grid: 1 is out of range"):
        MinimizerParams(grid=1)


def test_cobyla_does_not_re_evaluate_grid_points():
    # The fine grid skips coarse points; COBYLA's first points (x0, x0 + rhobeg e_i) are grid
    # points: looked up, not evaluated again.
    f = Recorder(lambda m: np.abs(m[:, 0] - 0.123) + (m[:, 1] + 0.456) ** 2)
    r = ErrorMinimizer(MinimizerParams(cobyla_maxiter=5, cobyla_gain=0.0)).minimize(f)
    assert r.cobyla_evaluations == 5
    rows = np.vstack([s[0] for s in f.seen])
    assert len(np.unique(rows, axis=0)) == len(rows)
