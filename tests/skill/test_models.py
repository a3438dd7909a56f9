"""Prediction models and model manager (§6.2.2, Def. 6.6, Eq. 6.8; models of §7.3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from swarm.errors import ConfigError
from swarm.skill.models import (
    ModelError,
    ModelManager,
    ModelParams,
    PolynomialModel,
    PredictionModel,
    RBFModel,
    thin,
    wrap,
)


def _relative(distance: np.ndarray, angle: np.ndarray, motor: np.ndarray,
              dt: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Next (distance, angle) of a static object seen by a differential-drive robot that drives
    at 0.5 v m/s and turns at 2 w rad/s for dt (translate, then rotate): a smooth nonlinear
    relation of 4 inputs, with the angle wrapped into (-pi, pi]."""
    v, w = motor[..., 0], motor[..., 1]
    px, py = distance * np.cos(angle) - 0.5 * v * dt, distance * np.sin(angle)
    turn = -2.0 * w * dt
    qx, qy = np.cos(turn) * px - np.sin(turn) * py, np.sin(turn) * px + np.cos(turn) * py
    return np.hypot(qx, qy), wrap(np.arctan2(qy, qx))


def _transition(rng: np.random.Generator, objects: tuple[str, ...] = ("object", "yellow")):
    """One experience (S(t-1), M(t-1), S(t)) with objects at random relative positions."""
    motor = rng.uniform(-1.0, 1.0, 2)
    prev, current = {}, {}
    for o in objects:
        d, a = rng.uniform(0.3, 3.0), rng.uniform(-math.pi, math.pi)
        d2, a2 = _relative(np.array(d), np.array(a), motor)
        prev[o] = {"angle": float(a), "distance": float(d)}
        current[o] = {"angle": float(a2), "distance": float(d2)}
    return prev, motor, current


# --- polynomial, Eq. 7.7 ----------------------------------------------------------------------

def test_polynomial_early_stopping_finds_the_degree():
    rng = np.random.default_rng(0)
    x = rng.uniform(-2.0, 2.0, (200, 1))
    noise = rng.normal(0.0, 0.05, 200)
    cubic = PolynomialModel().fit(x, 1 + 2 * x[:, 0] - 3 * x[:, 0] ** 2 + x[:, 0] ** 3 + noise)
    linear = PolynomialModel().fit(x, 1 + 2 * x[:, 0] + noise)
    assert (cubic.degree, linear.degree) == (3, 1)
    assert cubic.predict(np.array([[1.5]]))[0] == pytest.approx(1 + 3 - 6.75 + 3.375, abs=0.05)


def test_patience_looks_past_a_degree_without_gain():
    """An odd relation gains nothing from degree 2; patience 1 stops there, patience 2 goes on."""
    rng = np.random.default_rng(1)
    x = rng.uniform(-2.0, 2.0, (200, 1))
    y = np.sin(2 * x[:, 0]) + rng.normal(0.0, 0.01, 200)
    assert PolynomialModel(patience=1).fit(x, y).degree == 1
    assert PolynomialModel(patience=2).fit(x, y).degree >= 5


def test_polynomial_skips_underdetermined_degrees():
    """20 samples, 3 inputs: 16 train; degree 2 has C(5, 2) = 10 > 0.5 * 16 terms."""
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.0, 1.0, (20, 3))
    model = PolynomialModel().fit(X, X[:, 0] ** 2 + X[:, 1] * X[:, 2])
    assert list(model.validation_mse) == [1] and model.degree == 1


def test_polynomial_copes_with_a_constant_input():
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-1.0, 1.0, 100), np.zeros(100)])
    model = PolynomialModel().fit(X, X[:, 0] ** 2)
    assert model.degree == 2
    assert model.predict(np.array([[0.5, 0.0]]))[0] == pytest.approx(0.25, abs=1e-6)


# --- RBF, Eq. 7.8 -----------------------------------------------------------------------------

def test_rbf_fits_a_smooth_function():
    """sin(x0) cos(x1) on [-2, 2]^2 from 300 samples: held-out RMSE < 0.02 (measured ~0.007)."""
    rng = np.random.default_rng(4)
    X, Xt = rng.uniform(-2.0, 2.0, (300, 2)), rng.uniform(-2.0, 2.0, (500, 2))
    model = RBFModel().fit(X, np.sin(X[:, 0]) * np.cos(X[:, 1]))
    rmse = np.sqrt(np.mean((model.predict(Xt) - np.sin(Xt[:, 0]) * np.cos(Xt[:, 1])) ** 2))
    assert rmse < 0.02
    assert model.smoothing_used == 1e-3


def test_rbf_epsilon_is_the_old_rbf_node_distance():
    """eps = 1 / ((1/N)^(1/dim)) on unit-range inputs; a constant dimension does not count."""
    rng = np.random.default_rng(5)
    X = np.column_stack([rng.uniform(0.0, 5.0, (100, 2)), np.full(100, 7.0)])
    model = RBFModel().fit(X, X[:, 0])
    assert model.epsilon == pytest.approx(100 ** 0.5)
    assert model.predict(np.array([[2.0, 3.0, 7.0]]))[0] == pytest.approx(2.0, abs=0.02)


def test_rbf_keeps_the_most_recent_centres():
    X = np.tile(np.linspace(0.0, 1.0, 50)[:, None], (2, 1))
    y = np.r_[np.ones(50), -np.ones(50)]  # the world changed half-way
    model = RBFModel(max_centers=50).fit(X, y)
    assert model.centers == 50
    assert np.allclose(model.predict(X[:5]), -1.0, atol=0.01)


def test_coverage_centres_keep_the_sparse_past():
    rng = np.random.default_rng(3)
    X = np.r_[np.linspace(0.0, 1.0, 40)[:, None], rng.normal(0.5, 0.001, (260, 1))]
    y = np.r_[np.sin(3 * X[:40, 0]), np.full(260, np.sin(1.5))]  # a flood of one state comes last
    recent = RBFModel(max_centers=60).fit(X, y)
    covering = RBFModel(max_centers=60, select="coverage").fit(X, y)
    probe = np.linspace(0.0, 1.0, 11)[:, None]
    assert covering.centers == 60
    assert np.max(np.abs(covering.predict(probe) - np.sin(3 * probe[:, 0]))) < 0.05
    assert np.max(np.abs(recent.predict(probe) - np.sin(3 * probe[:, 0]))) > 0.5


def test_thin_drops_the_older_of_close_pairs_and_protects_the_newest():
    rng = np.random.default_rng(4)
    spread = rng.uniform(0.0, 1.0, (50, 2))
    flood = 0.5 + rng.normal(0.0, 0.002, (400, 2))
    X = np.r_[spread, flood, spread[:10] + 1e-9]
    keep = thin(X, 80, protect=30)  # rows 430-459 are protected: 20 of the flood, 10 duplicates
    assert len(keep) == 80 and np.all(np.diff(keep) > 0)
    assert set(range(len(X) - 30, len(X))) <= set(keep.tolist())
    assert np.count_nonzero(keep < 50) >= 36  # the sparse past stays (40 but for duplicates)
    assert np.count_nonzero((keep >= 50) & (keep < 430)) <= 14  # 380 of the flood: cut down
    # exact duplicates: the older one goes
    assert not set(range(10)) & set(keep.tolist())
    assert thin(X[:5], 10).tolist() == [0, 1, 2, 3, 4]


def test_rbf_survives_duplicate_and_degenerate_inputs():
    X = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 0.0]])
    y = np.array([1.0, 2.0, 2.0, 3.0])
    exact = RBFModel(smoothing=0.0).fit(X, y)  # singular: smoothing is raised
    assert exact.smoothing_used is not None and exact.smoothing_used > 0.0
    assert exact.predict(X[:1])[0] == pytest.approx(1.5, abs=0.05)
    assert np.isfinite(RBFModel().fit(X, y).predict(X)).all()
    same = RBFModel().fit(np.ones((20, 3)), np.full(20, 4.0))  # all centres coincide
    assert same.predict(np.zeros((3, 3))).tolist() == [4.0, 4.0, 4.0]


# --- prediction model, Def. 6.6 and Eq. 6.8 ----------------------------------------------------

def _linear_model(**overrides) -> PredictionModel:
    """distance' = distance + 0.1 m0, fitted exactly on min_samples samples; no refits."""
    params = ModelParams(**{"min_samples": 20, "refit_every": 10_000, **overrides})
    model = PredictionModel("distance", ("distance",), (0,), "poly", params)
    d = np.linspace(0.5, 2.5, 20)
    m = np.tile([-1.0, -0.5, 0.0, 0.5, 1.0], 4)  # not collinear with d
    model.experience(np.column_stack([d, m]), d + 0.1 * m, d)
    assert model.fitted
    return model


def test_score_is_n_over_the_squared_errors_of_the_last_n():
    model = _linear_model(score_window=3)
    assert model.score() == 0.0  # nothing scored yet
    errors = [0.1, -0.2, 0.3, 0.05, -0.4]
    d, m = np.full(5, 1.0), np.full(5, 0.5)
    model.experience(np.column_stack([d, m]), d + 0.05 + np.array(errors), d)
    assert model.score() == pytest.approx(3 / (0.3**2 + 0.05**2 + 0.4**2))  # Eq. 6.8, n = 3


def test_score_floor_keeps_a_perfect_model_finite():
    model = _linear_model()
    model.experience(np.array([[1.0, 0.5]]), np.array([1.05]), np.array([1.0]))
    assert model.score() == pytest.approx(1 / 1e-12, rel=1e-3)


def test_interest_signals_decide_what_is_learned():
    model = _linear_model()
    d, m = np.full(4, 1.0), np.full(4, 0.5)
    model.experience(np.column_stack([d, m]), d + 0.05 + np.array([0.01, -0.01, 0.01, -0.01]), d)
    assert len(model.y) == 20  # errors at the mean: no surprise, right sign: no mistake
    one = np.array([1.0])

    def learns(motor: float, real_next: float) -> int:
        return model.experience(np.array([[1.0, motor]]), np.array([real_next]), one)

    assert learns(0.5, 1.055) == 0  # neither: error 0.005, change +0.055 predicted +0.05
    assert learns(0.1, 0.995) == 1  # mistake: predicted +0.01, real -0.005, error 0.015 < 2 x mean
    assert learns(0.5, 1.10) == 1  # surprise: error 0.05 > 2 x mean ~0.01, sign right
    assert len(model.y) == 22


def test_unfitted_model_takes_every_experience():
    model = PredictionModel("distance", ("distance",), (0,), "rbf", ModelParams(min_samples=5))
    for k in range(4):
        assert model.experience(np.array([[1.0 + k, 0.0]]), np.array([1.0 + k]), np.array([1.0 + k])) == 1
    assert not model.fitted and model.score() == 0.0
    with pytest.raises(ModelError):
        model.predict({"distance": 1.0}, np.zeros((1, 1)))
    model.experience(np.array([[5.0, 0.0]]), np.array([5.0]), np.array([5.0]))
    assert model.fitted


def test_prediction_is_vectorised_over_candidates():
    model = PredictionModel("distance", ("distance", "angle"), (1,), "poly", ModelParams())
    rng = np.random.default_rng(6)
    X = rng.uniform(-1.0, 1.0, (60, 3))
    model.experience(X, X[:, 0] - 0.1 * X[:, 2] + 0.05 * X[:, 1] ** 2, X[:, 0])
    motor = rng.uniform(-1.0, 1.0, (200, 2))  # full motor vectors; the model uses column 1
    out = model.predict({"distance": 0.4, "angle": -0.3}, motor)
    assert out.shape == (200,)
    assert np.allclose(out, 0.4 - 0.1 * motor[:, 1] + 0.05 * 0.09, atol=1e-6)
    row = model.predict({"distance": 0.4, "angle": -0.3}, motor[7])
    assert row.shape == (1,) and row[0] == pytest.approx(out[7])


def test_angle_is_learned_across_the_wrap():
    """angle' = wrap(angle + 0.2 m0): training unwraps, prediction wraps back, scores see no 2 pi."""
    model = PredictionModel("angle", ("angle",), (0,), "poly", ModelParams(min_samples=40))
    rng = np.random.default_rng(7)
    a, m = rng.uniform(-math.pi, math.pi, 40), rng.uniform(-1.0, 1.0, 40)
    model.experience(np.column_stack([a, m]), wrap(a + 0.2 * m), a)
    assert model.degree == 1
    assert model.predict({"angle": 3.1}, np.array([[1.0]]))[0] == pytest.approx(3.3 - 2 * math.pi, abs=1e-6)
    model.experience(np.array([[3.1, 1.0], [-3.1, -1.0]]), wrap(np.array([3.3, -3.3])), np.array([3.1, -3.1]))
    assert max(model.errors) < 1e-6


# --- model manager, §6.2.2 --------------------------------------------------------------------

def test_models_are_generated_per_new_feature():
    manager = ModelManager()
    manager.observe(*_transition(np.random.default_rng(8)))
    assert manager.targets == ("angle", "distance")
    got = {(m.inputs, m.kind) for m in manager.models("angle")}
    assert got == {(("angle",), "poly"), (("angle",), "rbf"),
                   (("angle", "distance"), "poly"), (("angle", "distance"), "rbf")}
    assert {m.inputs for m in manager.models("distance")} == {("distance",), ("distance", "angle")}
    assert all(m.actuators == (0, 1) and len(m.y) == 2 for m in manager.models("distance"))
    assert manager.best("angle") is None and manager.status()["angle"]["kind"] is None
    with pytest.raises(ModelError):
        manager.observe({}, [0.0, 0.0, 0.0], {})


def test_own_motion_is_an_extra_input_set_never_a_target():
    manager = ModelManager()
    prev, motor, current = _transition(np.random.default_rng(8))
    manager.observe(prev, motor, current, own={"self.w": 0.5, "self.v": 0.1})
    assert manager.targets == ("angle", "distance") and manager.own_features == ("self.v", "self.w")
    assert {m.inputs for m in manager.models("angle")} == {
        ("angle",), ("angle", "distance"), ("angle", "distance", "self.v", "self.w")}
    restored = ModelManager.from_dict(json.loads(json.dumps(manager.to_dict())))
    assert restored.own_features == manager.own_features


def test_own_motion_explains_a_lagging_motor():
    """A yaw rate that follows its command with a lag (w' = w + 0.4 (cmd - w), as the world's
    force-limited wheels do): the next bearing depends on the current yaw rate, which only the
    models with the robot's own motion see; Eq. 6.11 picks one of them, and it predicts far
    better than the best model without it."""
    rng = np.random.default_rng(21)
    manager, w = ModelManager(), 0.0
    for _ in range(400):
        cmd = rng.uniform(-1.0, 1.0, 2)
        d, a = rng.uniform(0.3, 3.0), rng.uniform(-math.pi, math.pi)
        w_next = w + 0.4 * (cmd[1] - w)
        _, a2 = _relative(np.array(d), np.array(a), np.array([0.0, w_next]))
        manager.observe({"object": {"angle": a, "distance": d}}, cmd,
                        {"object": {"angle": float(a2), "distance": d}}, own={"self.w": w})
        w = w_next
    best = manager.best("angle")
    assert "self.w" in best.inputs
    without = max((m for m in manager.models("angle") if "self.w" not in m.inputs and m.fitted),
                  key=lambda m: m.score())
    assert best.score() > 10 * without.score()


def test_at_most_max_refits_models_are_fitted_per_observe():
    manager = ModelManager(ModelParams(min_samples=2))
    rng = np.random.default_rng(9)
    manager.observe(*_transition(rng))  # 2 objects: every model has its 2 samples
    fitted = [m.fitted for t in manager.targets for m in manager.models(t)]
    assert sum(fitted) == 1
    for _ in range(7):
        manager.observe(*_transition(rng))
    assert all(m.fitted for t in manager.targets for m in manager.models(t))


def _held_out_rmse(model: PredictionModel, rng: np.random.Generator) -> float:
    d, a = rng.uniform(0.3, 3.0, 500), rng.uniform(-math.pi, math.pi, 500)
    motor = rng.uniform(-1.0, 1.0, (500, 2))
    d2, a2 = _relative(d, a, motor)
    want = {"distance": d2, "angle": a2}[model.target]
    err = model.predict({"distance": d, "angle": a}, motor) - want
    return float(np.sqrt(np.mean(wrap(err) ** 2)))


def test_the_best_scoring_model_is_chosen_and_improves_with_data():
    """Eq. 6.11: the model used is the one with the highest score (Eq. 6.8), and it predicts
    held-out transitions better with more data.

    §7.4 reports the polynomial chosen first and the RBF later. With the models learning the
    change of the feature (models.py) we measured, over 5 seeds of this data: at 30 steps the
    polynomial is best for the angle in 3 of 5 seeds and the RBF for the distance in 5 of 5; at
    300 and 600 steps the RBF is best for both in every seed; at 1,500 steps the polynomial is
    best for the distance (held-out RMSE 0.0006 m against 0.002) and the RBF for the angle. So
    the thesis' order is not what we see; the test asserts only what Eq. 6.8/6.11 promise."""
    rng, test_rng = np.random.default_rng(10), np.random.default_rng(11)
    manager = ModelManager()
    for _ in range(30):
        manager.observe(*_transition(rng))
    early = {t: manager.best(t) for t in ("angle", "distance")}
    early_rmse = {t: _held_out_rmse(m, test_rng) for t, m in early.items()}
    for _ in range(570):
        manager.observe(*_transition(rng))
    for t in early:
        late = manager.best(t)
        assert late.score() == max(m.score() for m in manager.models(t) if m.fitted)
        assert _held_out_rmse(late, test_rng) < 0.8 * early_rmse[t]
        status = manager.status()[t]
        assert (status["kind"], status["degree"], status["score"]) == (late.kind, late.degree, late.score())


def test_checkpoint_round_trip_predicts_the_same():
    rng = np.random.default_rng(12)
    manager = ModelManager()
    for _ in range(60):
        manager.observe(*_transition(rng))
    restored = ModelManager.from_dict(json.loads(json.dumps(manager.to_dict())))
    assert restored.status() == manager.status()
    motor = rng.uniform(-1.0, 1.0, (200, 2))
    features = {"angle": 0.3, "distance": 1.2}
    for t in manager.targets:
        for a, b in zip(manager.models(t), restored.models(t)):
            assert a.fitted == b.fitted and list(a.y) == list(b.y)
            if a.fitted:
                assert np.allclose(a.predict(features, motor), b.predict(features, motor), atol=1e-12)
    step = _transition(rng)
    manager.observe(*step)
    restored.observe(*step)
    assert restored.status() == manager.status()


def test_checkpoint_errors_are_typed():
    data = ModelManager().to_dict()
    with pytest.raises(ModelError):
        ModelManager.from_dict({**data, "version": 99})
    with pytest.raises(ModelError):
        ModelManager.from_dict({**data, "models": [{"target": "angle"}]})


def test_params_are_validated_with_the_key_named():
    with pytest.raises(ConfigError, match="skill.score_window"):
        ModelParams(score_window=0)
    with pytest.raises(ConfigError, match="skill.kinds"):
        ModelParams(kinds=("spline",))
    assert ModelParams.from_dict(ModelParams().to_dict()) == ModelParams()


def test_the_rbf_takes_over_a_sharp_nonlinearity_as_data_grow():
    """§7.4's model switching, the part that holds for us: on a relation a polynomial of degree
    <= 10 cannot follow (a smoothed step, x' = x + 0.1 m0 + 0.1 tanh(20 x), noise 0.005) the RBF
    is the best model (Eq. 6.11) in at least 90 % of the ticks after 1,000 experiences, in every
    seed. The other half of the claim, the polynomial first, we do not see robustly: over the
    first 150 experiences the polynomial was best in 10-100 % of the ticks (mean 0.6, 8 seeds),
    so it is not asserted (see the test above and the report's "models" plot)."""
    for seed in range(4):
        rng, manager, rbf_best, ticks = np.random.default_rng(seed), ModelManager(), 0, 0
        for i in range(1500):
            x, motor = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0, 2)
            nxt = x + 0.1 * motor[0] + 0.1 * np.tanh(20 * x) + 0.005 * rng.normal()
            manager.observe({"o": {"x": x}}, motor, {"o": {"x": nxt}})
            if i >= 1000:
                ticks += 1
                rbf_best += manager.best("x").kind == "rbf"
        assert rbf_best >= 0.9 * ticks, (seed, rbf_best / ticks)


@pytest.mark.parametrize("seed", range(5))
def test_the_ridge_fit_is_scikit_learns_bit_for_bit(seed):
    """`ridge` replaces Ridge(alpha=RIDGE_ALPHA).fit in the polynomial fit: the same coefficients
    and intercept to the last bit, for tall bases (the fit's own) and wide ones (sklearn's path)."""
    from sklearn.linear_model import Ridge

    from swarm.skill.models import RIDGE_ALPHA, ridge

    rng = np.random.default_rng(seed)
    for n, p in ((800, 35), (40, 3), (200, 66), (12, 30), (5, 5)):
        X = rng.normal(size=(n, p)) * rng.uniform(0.1, 3.0, p) + rng.normal(size=p)
        y = rng.normal(size=n) * 3.0 + 1.0
        coef, intercept = ridge(X, y)
        ref = Ridge(alpha=RIDGE_ALPHA).fit(X, y)
        assert np.array_equal(coef, ref.coef_) and intercept == float(ref.intercept_), (n, p)
    # a singular basis (two equal columns, no penalty): scikit-learn's fallback decides
    X = rng.normal(size=(50, 3))
    X = np.column_stack([X, X[:, 0]])
    coef, _ = ridge(X, X[:, 1], alpha=0.0)
    assert np.allclose(coef, Ridge(alpha=0.0).fit(X, X[:, 1]).coef_)


@pytest.mark.parametrize("dim", [1, 2, 4, 7])
@pytest.mark.parametrize("degree", [1, 2, 3, 6, 10])
def test_poly_features_and_min_max_are_scikit_learns_bit_for_bit(dim, degree):
    from sklearn.preprocessing import MinMaxScaler, PolynomialFeatures

    from swarm.skill.models import min_max, monomials, poly_features

    rng = np.random.default_rng(dim * 100 + degree)
    X = rng.normal(size=(60, dim)) * rng.uniform(0.1, 10, dim)
    X[:, 0] = 3.0  # a constant column: scale 2 as in scikit-learn
    scaler = MinMaxScaler((-1.0, 1.0)).fit(X)
    scale, offset = min_max(X)
    assert np.array_equal(scale, scaler.scale_) and np.array_equal(offset, scaler.min_)
    z = X * scale + offset
    assert np.array_equal(z, scaler.transform(X))
    basis = PolynomialFeatures(degree, include_bias=False).fit(z)
    assert np.array_equal(monomials(dim, degree)[0], basis.powers_)
    ours, theirs = poly_features(z, degree), basis.transform(z)
    assert ours.flags.c_contiguous == theirs.flags.c_contiguous
    assert np.array_equal(ours, theirs)


def _thin_full(X: np.ndarray, keep: int, protect: int = 0) -> np.ndarray:
    """`thin` as it was defined, a full k = 2 query of every round's tree."""
    n = len(X)
    if n <= keep:
        return np.arange(n)
    lo, span = X.min(axis=0), np.ptp(X, axis=0)
    Xs = (X - lo) / np.where(span > 0, span, 1.0)
    alive = np.ones(n, dtype=bool)
    first_protected = n - min(protect, keep)
    while (excess := int(alive.sum()) - keep) > 0:
        idx = np.flatnonzero(alive)
        d, j = cKDTree(Xs[idx]).query(Xs[idx], k=2)
        budget, dropped = min(excess, max(1, len(idx) // 4)), 0
        # the pairs in plain Python lists: this loop ran on numpy scalars at ~5 ms a call
        order = np.argsort(d[:, 1], kind="stable")
        first, second = idx[order].tolist(), idx[j[order, 1]].tolist()
        live = alive.tolist()
        for a, b in zip(first, second):
            victim = a if a < b else b
            if not (live[a] and live[b]) or victim >= first_protected:
                continue
            live[victim] = False
            dropped += 1
            if dropped >= budget:
                break
        alive = np.array(live, dtype=bool)
        if dropped == 0:  # every close pair is protected: drop the oldest unprotected rows
            alive[idx[:excess]] = False
    return np.flatnonzero(alive)


@pytest.mark.parametrize("seed", range(12))
def test_thin_asks_fewer_queries_and_keeps_the_same_rows(seed):
    rng = np.random.default_rng(seed)
    n, dim = int(rng.integers(40, 1100)), int(rng.integers(1, 7))
    X = rng.normal(size=(n, dim))
    flood = rng.random(n) < 0.4
    X[flood] *= 0.01  # a regime of near-identical samples
    dup = rng.choice(n, size=n // 10)
    X[dup] = X[rng.choice(n, size=n // 10)]  # exact duplicates: ties at distance 0
    X[rng.random(n) < 0.1, 0] = 0.5  # ties in one column
    X = np.round(X, int(rng.integers(1, 4)))  # coarse values: many equal distances
    for keep, protect in ((n // 3, n // 12), (n - 25, 250), (max(2, n // 10), 0), (n - 1, n)):
        if keep >= 1:
            assert thin(X, keep, protect).tolist() == _thin_full(X, keep, protect).tolist()


def test_predictions_are_the_regressors_own_bit_for_bit():
    """RBFModel.predict skips RBFInterpolator.__call__'s checks, PolynomialModel.predict builds
    its powers in place: both give what the plain computations give, to the last bit."""
    rng = np.random.default_rng(5)
    X = rng.uniform(-2, 2, (400, 4))
    y = np.sin(X[:, 0]) * X[:, 1] + 0.1 * X[:, 2] ** 3
    rbf = RBFModel(smoothing=1e-3, max_centers=300).fit(X, y)
    x = rng.uniform(-2, 2, (7, 4))
    for rows in (x[:1], x[:3], x):
        expected = rbf._rbf((rows[:, rbf._live] - rbf._lo) / rbf._span)
        assert np.array_equal(rbf.predict(rows), expected)
    poly = PolynomialModel(max_degree=6).fit(X, y)
    z = x * poly._affine[0] + poly._affine[1]
    zp = np.cumprod(np.concatenate([np.ones((*z.shape, 1)), np.repeat(z[:, :, None], poly.degree, 2)],
                                   axis=2), axis=2)
    terms = np.ones((len(z), len(poly._powers)))
    for i in range(z.shape[1]):
        terms *= zp[:, i, poly._powers[:, i]]
    assert np.array_equal(poly.predict(x), terms @ poly._coef + poly._intercept)
