"""Prediction models and the model manager (§6.2.2, Def. 6.6, Eq. 6.8; models of §7.3).

A prediction model (Def. 6.6) predicts the next value of one perceptual feature from features of
the same object and the motor command. The model manager creates, for every feature it perceives
for the first time, competing models (input sets x regression kinds), updates them with the
experiences that raise an interest signal (surprise or mistake, §6.2.2.2) and scores them by the
inverse mean squared error of their last n predictions (Eq. 6.8); `best` is m_best of Eq. 6.11.

Regressors, with scikit-learn and scipy doing the fitting:
- `PolynomialModel`, Eq. 7.7, degree by early stopping. Eq. 7.7 is the tensor-product
  polynomial (every variable up to degree d); we use sklearn's total-degree basis (sum of the
  exponents <= d): the same family of polynomials reachable by raising d, far fewer terms
  (C(n+d, d) instead of (d+1)^n), so higher degrees become affordable at all. Inputs are scaled
  to [-1, 1] (MinMaxScaler) so high powers stay well conditioned; Ridge with a tiny penalty
  (1e-8) solves the least-squares problem, copes with rank deficiency (a constant motor
  component) and, by Cholesky, is ~4x faster than LinearRegression's SVD at degree 7. The
  scaling, the basis and the Ridge are computed as scikit-learn computes them, bit for bit, in
  plain numpy (`min_max`, `poly_features`, `ridge`): its input validation was over half a fit.
- `RBFModel`, Eq. 7.8, `scipy.interpolate.RBFInterpolator` with the multiquadric kernel and
  smoothing rho = 0.001 (§7.3). RBFInterpolator's kernel is -sqrt(1 + (eps r)^2) with smoothing
  added to the diagonal, which is exactly the old `scipy.interpolate.Rbf` system (phi(r) =
  sqrt((r/e)^2 + 1), matrix Phi - rho I) the thesis used, with eps = 1/e. The thesis' e
  ("(1/N) sum ||x_i||", §7.3) is garbled; we take the old Rbf default it came from, the
  "approximate average distance between nodes" ((product of the bounding-box edges) / N)^(1/dim),
  over the non-degenerate dimensions. Inputs are first scaled per dimension by the training
  range, so angles, metres and motor units weigh alike and every edge is 1.

Choices where the thesis is open:
- Models are per feature name and object-independent: their inputs are features of the same
  object (e.g. the next angle of X from the angle and distance of X and the motor command) and
  they are trained on the experiences of all objects, so what is learned on the object also
  applies to a base. Generated input sets: {f}, all features of the object where f was first
  seen, and, when the robot passes its own measured motion (`own`, e.g. "self.v" and "self.w"),
  all those plus its motion; actuators: all motor components. The third set is ours: the
  world's wheels are velocity motors with limited force, so a yaw-rate command needs ~3 ticks
  to take effect (0.6 rad/s per 0.1 s tick, measured) and the change of an angle over one tick
  follows the current yaw rate more than the command. Without it the models (Def. 6.6 over
  S(t), M(t) only) averaged over the hidden motion, and the error minimizer's one-step choice
  flipped the command every tick while the robot went on turning the same way. Which set
  predicts best is left to the score (Eq. 6.11), as for the thesis' sets.
- Angle features wrap at +-pi: the real next value is unwrapped to within pi of the current
  value before training and scoring (the regressor sees a continuous relation); `predict`
  returns values wrapped back into (-pi, pi], the range of the perception.
- Surprise: |error| > surprise_factor x the mean |error| of the model's last score_window
  predictions (the error history relevant to the current fit); no history, no surprise.
  Mistake: predicted and real change have strictly opposite signs (a zero change on either side
  is no mistake, so a standing robot does not flood the training set).
- Early stopping (§7.3 "until no significant increase in accuracy"): every k-th sample is held
  out; degrees 1, 2, ... are tried while the validation MSE drops by min_improvement, stopping
  after `patience` degrees without gain, at a degree with more terms than max_terms_fraction of
  the training part, or once the MSE is at rounding level; the chosen degree is refitted on all.
- A model not fitted yet takes every experience until it has min_samples; afterwards only the
  interesting ones. A model is due for a refit after refit_every new samples; the manager fits at
  most max_refits due models per `observe` (never-fitted first, then most new samples), so one
  control tick pays for at most one fit. Each fit trims the training set to max_samples:
  the newest quarter stays, the older part is thinned where it is densest in input space
  (`thin`; "recent" keeps only the newest, as before). Measured on ctf1 with learned skills:
  40 % of the angle models' recent samples were taken with the object under 0.25 m, pushed by
  the robot, where the bearing jumps regardless of the motors; kept by recency they crowded out
  the open-field samples and the learned turn lost its sign. An RBF takes the max_centers most
  recent samples as centres.
- Score before any scored prediction is 0.0; the squared-error sum is floored at score_floor.
- The manager is deterministic (no randomness is needed); checkpoints (`to_dict`) hold the
  training data and error windows and restore the very same fits by refitting.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from scipy import linalg
from scipy.interpolate import RBFInterpolator

try:  # what RBFInterpolator.__call__ computes for unchunked input, without its checks
    from scipy.interpolate._rbfinterp_pythran import _build_evaluation_coefficients
except ImportError:  # another scipy: the public call
    _build_evaluation_coefficients = None
from scipy.spatial import cKDTree
from sklearn import config_context
from sklearn.linear_model import Ridge

from swarm.errors import SwarmError
from swarm.params import Params, derive, inherit, param
from swarm.skill.config import MODEL_KINDS, SkillConfig, check_parts

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
RIDGE_ALPHA = 1e-8
"""Ridge penalty of the polynomial fit: just enough to make rank-deficient bases solvable."""


class ModelError(SwarmError):
    """A prediction model was used against its contract (predict before fit, wrong motor size)
    or a checkpoint cannot be restored."""


@dataclass(frozen=True)
class ModelParams(Params, key="skill"):
    """The model manager (§6.2.2) and its regressors (§7.3); thesis values where it has one. The
    fields a robot's `SkillConfig` has too are declared there (`inherit`); `from_config`."""

    kinds: tuple[str, ...] = inherit(SkillConfig, "kinds")
    """Regression kinds generated per input set (§7.3: polynomials and RBF)."""
    score_window: int = inherit(SkillConfig, "score_window")
    """n of the score, Eq. 6.8: the last n predictions count (ours)."""
    max_degree: int = inherit(SkillConfig, "max_degree")
    """Largest polynomial degree (§7.3: ten)."""
    min_improvement: float = param(0.05, lo=0.0, hi=1.0)
    """Early stopping: a degree must lower the validation MSE by this fraction to count (ours)."""
    patience: int = param(2, lo=1, hi=10, integer=True)
    """Early stopping: stop after this many degrees in a row without improvement (ours: 2, since an
    odd relation such as sin gains nothing from degree 2 but much from 3)."""
    validation_every: int = param(5, lo=2, hi=100, integer=True)
    """Early stopping: every k-th sample is held out for validation (ours)."""
    max_terms_fraction: float = param(0.5, lo=0.01, hi=1.0)
    """Early stopping: skip degrees with more terms than this fraction of the training samples (ours)."""
    rbf_smoothing: float = inherit(SkillConfig, "rbf_smoothing")
    """Smoothing constant rho of the RBF model (§7.3: 0.001)."""
    rbf_degree: int = param(0, lo=0, hi=2, integer=True)
    """Degree of the polynomial tail RBFInterpolator adds (ours: 0, the minimum for the
    multiquadric and nearest to the thesis' tail-less Rbf; 1 adds a linear tail)."""
    max_centers: int = inherit(SkillConfig, "max_centers")
    """Most recent samples an RBF model keeps as centres (ours: bounds its cost)."""
    min_samples: int = param(15, lo=2, hi=100_000, integer=True)
    """Samples a model collects (all experiences) before it is first fitted (ours)."""
    refit_every: int = param(25, lo=1, hi=100_000, integer=True)
    """Refit after this many new training samples (ours; a polynomial fit with its degree search: ~40 ms)."""
    max_refits: int = param(1, lo=1, hi=1000, integer=True)
    """The manager fits at most this many due models per `observe`; the others wait (ours: bounds
    the cost of one control tick)."""
    max_samples: int = param(1000, lo=2, hi=1_000_000, integer=True)
    """Training set cap at each fit (ours); which samples stay is `trim`'s choice."""
    trim: str = param("coverage", choices=("coverage", "recent"))
    """How a full training set is cut back to max_samples (ours): "recent" keeps the newest;
    "coverage" keeps the newest `keep_recent` fraction and thins the older part where it is
    densest in the (range-scaled) input space, dropping the older sample of the closest pairs."""
    keep_recent: float = param(0.25, lo=0.0, hi=1.0)
    """Coverage trimming: this fraction of max_samples, the newest, is never thinned (ours)."""
    surprise_factor: float = param(2.0, lo=0.0)
    """Surprise signal: error > this x the model's mean error (§6.2.2.2: twice)."""
    score_floor: float = param(1e-12, lo=1e-300)
    """Floor on the squared-error sum of Eq. 6.8, so a perfect model scores finitely (ours)."""
    angular: tuple[str, ...] = param(("angle",))
    """Features that wrap around at +-pi (ours: the bearing "angle" of §7.3)."""

    def check(self) -> None:
        check_parts(self)

    @classmethod
    def from_config(cls, config: SkillConfig) -> ModelParams:
        """The model manager's parameters of a robot's skill config."""
        return derive(cls, config)


def wrap(a: np.ndarray | float) -> np.ndarray:
    """Angles mapped into (-pi, pi] (the perception's range)."""
    r = np.remainder(np.asarray(a, dtype=float) + math.pi, 2 * math.pi) - math.pi  # [-pi, pi)
    return np.where(r == -math.pi, math.pi, r)


def ridge(X: np.ndarray, y: np.ndarray, alpha: float = RIDGE_ALPHA) -> tuple[np.ndarray, float]:
    """(coef, intercept) of `Ridge(alpha).fit(X, y)` for dense X with more rows than columns,
    computed as scikit-learn does it (centre X and y, solve (X'X + alpha I) w = X'y by
    Cholesky, intercept = mean y - mean X . w), bit for bit (checked against it in
    tests/skill/test_models.py), without its input validation (1.7 ms against 0.3 ms a fit of
    800 x 35). Other shapes, and a system Cholesky cannot solve, go to scikit-learn itself."""
    n, p = X.shape
    if n > p:
        x_mean, y_mean = np.average(X, axis=0), np.average(y, axis=0)
        xc = X - x_mean
        a = xc.T @ xc
        a.flat[::p + 1] += alpha
        try:
            coef = linalg.solve(a, xc.T @ (y - y_mean)[:, None], assume_a="pos",
                                overwrite_a=True).T.ravel()
            return coef, float(y_mean - x_mean @ coef)
        except linalg.LinAlgError:
            pass
    with config_context(assume_finite=True, skip_parameter_validation=True):
        fit = Ridge(alpha=alpha).fit(X, y)
    return fit.coef_, float(fit.intercept_)


def min_max(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(scale, offset) of `MinMaxScaler((-1, 1)).fit(X)` (its `scale_`, `min_`), computed as
    scikit-learn computes them; z = X * scale + offset is its `transform`, bit for bit (checked
    in tests/skill/test_models.py). A constant column gets scale 2, as there."""
    lo, hi = np.nanmin(X, axis=0), np.nanmax(X, axis=0)
    span = hi - lo
    span[span < 10 * np.finfo(span.dtype).eps] = 1.0
    scale = 2.0 / span
    return scale, -1.0 - lo * scale


@lru_cache(maxsize=256)
def monomials(dim: int, degree: int) -> tuple[np.ndarray, tuple[tuple[int, int, int, int], ...]]:
    """The total-degree basis of `PolynomialFeatures(degree, include_bias=False)` on `dim`
    inputs: its `powers_` (terms x dim, in its column order) and the column products that build
    it, (start, end, feature, out): columns [start, end) times input `feature` go to the
    columns from `out` on, as its dense `transform` builds them."""
    powers = [np.bincount(c, minlength=dim) for d in range(1, degree + 1)
              for c in itertools.combinations_with_replacement(range(dim), d)]
    steps = []
    index = list(range(dim + 1))
    current = dim
    for _ in range(2, degree + 1):
        new_index, end = [], index[-1]
        for f in range(dim):
            start = index[f]
            new_index.append(current)
            nxt = current + end - start
            if nxt <= current:
                break
            steps.append((start, end, f, current))
            current = nxt
        new_index.append(current)
        index = new_index
    out = np.array(powers, dtype=np.intp).reshape(-1, dim)
    out.flags.writeable = False
    return out, tuple(steps)


def poly_features(z: np.ndarray, degree: int) -> np.ndarray:
    """`PolynomialFeatures(degree, include_bias=False).fit_transform(z)` for dense z, bit for bit
    (the same products in the same order), without scikit-learn's validation."""
    n, dim = z.shape
    powers, steps = monomials(dim, degree)
    out = np.empty((n, len(powers)))  # C order, as scikit-learn's (the Ridge's products see it)
    out[:, :dim] = z
    for start, end, f, col in steps:
        np.multiply(out[:, start:end], z[:, f:f + 1], out=out[:, col:col + end - start], casting="no")
    return out


class PolynomialModel:
    """Polynomial of Eq. 7.7 in total-degree form, degree by early stopping on a held-out part."""

    def __init__(self, max_degree: int = 10, min_improvement: float = 0.05, patience: int = 2,
                 validation_every: int = 5, max_terms_fraction: float = 0.5) -> None:
        self.max_degree = max_degree
        self.min_improvement = min_improvement
        self.patience = patience
        self.validation_every = validation_every
        self.max_terms_fraction = max_terms_fraction
        self.degree: int | None = None
        """Chosen degree d of Eq. 7.7, None before `fit`."""
        self.validation_mse: dict[int, float] = {}
        """Validation MSE of every degree tried in the last `fit`."""
        self._fitted = False

    def fit(self, X: np.ndarray, y: np.ndarray) -> PolynomialModel:
        """Choose d (1, 2, ... while the validation MSE improves by min_improvement), refit on all.

        The training data are finite (the manager drops other rows), so scikit-learn's checks of
        the inputs and parameters are skipped: they were a third of a fit's cost."""
        X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
        with config_context(assume_finite=True, skip_parameter_validation=True):
            return self._fit(X, y)

    def _fit(self, X: np.ndarray, y: np.ndarray) -> PolynomialModel:
        n, dim = X.shape
        held = np.zeros(n, dtype=bool)
        # the most recent 1/validation_every of the samples: they arrive in time order, and a
        # strided hold-out of a trajectory sits next to its training neighbours and hides
        # over-fitting (degree 9 chosen on babbling data, RMSE of metres off the trajectory)
        held[n - n // self.validation_every:] = True
        self.validation_mse = {}
        best, best_mse, misses = 1, math.inf, 0
        if held.sum() >= 2:
            train, val = ~held, held
            # degrees whose C(dim + d, d) terms (with the intercept) fit the training part
            top = max(d for d in range(1, self.max_degree + 1)
                      if d == 1 or math.comb(dim + d, d) <= self.max_terms_fraction * train.sum())
            # one basis of degree `top`; degree d uses its columns of total degree <= d
            scale, offset = min_max(X[train])
            features = poly_features(X * scale + offset, top)  # row by row: one call for both parts
            f_train, f_val = features[train], features[val]
            order = monomials(dim, top)[0].sum(axis=1)
            exact = 1e-12 * max(float(np.var(y)), 1e-300)  # MSE at rounding level: nothing to gain
            for d in range(1, top + 1):
                if best_mse <= exact:
                    break
                cols = order <= d
                coef, intercept = ridge(f_train[:, cols], y[train])
                mse = float(np.mean((f_val[:, cols] @ coef + intercept - y[val]) ** 2))
                self.validation_mse[d] = mse
                if mse < best_mse * (1.0 - self.min_improvement):
                    best, best_mse, misses = d, mse, 0
                else:
                    misses += 1
                    if misses >= self.patience:
                        break
        self.degree = best
        # scale, basis and Ridge of degree `best`, fitted on all samples
        scale, offset = min_max(X)
        coef, intercept = ridge(poly_features(X * scale + offset, best), y)
        # prediction in plain numpy from the fitted parts: sklearn's input validation costs
        # ~0.4 ms a call, and the model manager predicts one row per model on every tick
        self._affine = (scale, offset)
        self._powers = monomials(dim, best)[0]
        self._columns = [self._powers[:, i].copy() for i in range(dim)]
        self._coef, self._intercept = coef, float(intercept)
        self._fitted = True
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """m^poly(x) for each row of X, shape (k,)."""
        if not self._fitted:
            raise ModelError("PolynomialModel.predict before fit")
        z = np.asarray(X, dtype=float) * self._affine[0] + self._affine[1]
        # z_i^0 .. z_i^d by repeated products, then one gather per input dimension, multiplied
        # in dimension order (1 * a is a, so starting from the first gather is the same product)
        zp = np.empty((*z.shape, self.degree + 1))
        zp[:, :, 0] = 1.0
        zp[:, :, 1:] = z[:, :, None]
        np.cumprod(zp, axis=2, out=zp)
        cols = self._columns
        terms = np.ascontiguousarray(zp[:, 0, cols[0]])  # C order, as the product below expects
        for i in range(1, len(cols)):
            terms *= zp[:, i, cols[i]]
        return terms @ self._coef + self._intercept


class RBFModel:
    """Multiquadric RBF of Eq. 7.8 on range-scaled inputs, at most max_centers centres: the most
    recent (`select="recent"`) or, with "coverage", a quarter most recent and the rest thinned
    to cover the input space (`thin`).

    Input dimensions constant over the centres carry no information and are left out (they would
    make a polynomial tail rank deficient); if all centres coincide the model predicts their mean.
    If the linear system is singular (duplicate centres with smoothing 0), the smoothing is raised
    tenfold up to three times; if that fails too the model predicts the mean (logged).
    """

    def __init__(self, smoothing: float = 1e-3, max_centers: int = 300, degree: int = 0,
                 select: str = "recent") -> None:
        self.smoothing = smoothing
        self.max_centers = max_centers
        self.select = select
        self.tail_degree = degree
        self.smoothing_used: float | None = None
        """Smoothing of the last successful fit (larger than `smoothing` after a fallback)."""
        self.epsilon: float | None = None
        """Shape parameter eps of RBFInterpolator, 1 / (average distance between nodes)."""
        self.centers = 0
        self._live: np.ndarray | None = None
        self._lo = self._span = np.zeros(0)
        self._rbf: RBFInterpolator | None = None
        self._mean = 0.0

    def fit(self, X: np.ndarray, y: np.ndarray) -> RBFModel:
        """Fit on max_centers rows of (X, y) (rows in time order), chosen by `select`."""
        X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
        if self.select == "coverage":
            keep = thin(X, self.max_centers, self.max_centers // 4)
            X, y = X[keep], y[keep]
        else:
            X, y = X[-self.max_centers:], y[-self.max_centers:]
        lo, edges = X.min(axis=0), np.ptp(X, axis=0)
        self._live = edges > 0
        self._lo, self._span = lo[self._live], edges[self._live]
        self.centers, self._mean, self._rbf = len(X), float(np.mean(y)), None
        live = int(self._live.sum())
        if live == 0:
            self.epsilon, self.smoothing_used = None, None
            return self
        # old Rbf's "average distance between nodes", ((prod of the edges) / N)^(1/dim); scaled
        # edges are all 1
        self.epsilon = 1.0 / (1.0 / len(X)) ** (1.0 / live)
        Xs = (X[:, self._live] - self._lo) / self._span
        base = max(self.smoothing, 1e-3)
        for s in (self.smoothing, 10 * base, 100 * base, 1000 * base):
            try:
                self._rbf = RBFInterpolator(Xs, y, kernel="multiquadric", epsilon=self.epsilon,
                                            smoothing=s, degree=self.tail_degree)
                self.smoothing_used = s
                break
            except (np.linalg.LinAlgError, ValueError) as e:
                log.debug("RBF fit with smoothing %g failed: %s", s, e)
        if self._rbf is None:
            log.warning("RBF fit failed on %d centres; predicting their mean", len(X))
            self.smoothing_used = None
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """m^rbf(x) for each row of X, shape (k,)."""
        if self._live is None:
            raise ModelError("RBFModel.predict before fit")
        X = np.asarray(X, dtype=float)
        if self._rbf is None:
            return np.full(len(X), self._mean)
        x = np.ascontiguousarray((X[:, self._live] - self._lo) / self._span)
        r = self._rbf
        if _build_evaluation_coefficients is None or len(x) > 1000:
            return r(x)
        # RBFInterpolator.__call__ without its checks and chunking (a third of a call's cost on
        # one row): the same kernel evaluation and product, bit for bit (tests/skill/test_models.py)
        vec = _build_evaluation_coefficients(x, r.y, r.kernel, r.epsilon, r.powers, r._shift, r._scale)
        return (vec @ r._coeffs)[:, 0]


def thin(X: np.ndarray, keep: int, protect: int = 0) -> np.ndarray:
    """Indices (ascending) of `keep` rows of X (rows in time order) that cover its input space.

    The last `protect` rows always stay. Columns are scaled to [0, 1] by their range; then, in
    rounds, the closest pairs of rows (nearest neighbours by scipy's cKDTree) lose their older
    member, until `keep` remain. A regime that floods the stream with similar samples (a robot
    pressing against an object produces hundreds of surprising, near-identical ones) then keeps
    its share of the input space, not of the time, and the models still know the rest.

    A round asks the tree of the rows still alive only for the rows whose nearest neighbour is
    not known: a row's nearest neighbour stays its nearest, at the same distance, while it is
    alive, if it was the only one at that distance (a k = 3 query showed it strictly nearer than
    the next). Ties and duplicates are asked again every round, as k = 2 queries of that round's
    tree, so the result is the one of a full k = 2 query in every round, bit for bit (a test
    keeps the two equal). On the training sets of a ctf3 run (400 calls) a call costs a fifth
    less; the multi-round thinning of an RBF's centres gains most."""
    n = len(X)
    if n <= keep:
        return np.arange(n)
    lo, span = X.min(axis=0), np.ptp(X, axis=0)
    Xs = (X - lo) / np.where(span > 0, span, 1.0)
    alive = np.ones(n, dtype=bool)
    first_protected = n - min(protect, keep)
    nn_d = np.zeros(n)  # each row's nearest other row, its distance, and whether that lasts
    nn = np.zeros(n, dtype=np.intp)
    lasting = np.zeros(n, dtype=bool)
    while (excess := int(alive.sum()) - keep) > 0:
        idx = np.flatnonzero(alive)
        tree = cKDTree(Xs[idx])
        budget, dropped = min(excess, max(1, len(idx) // 4)), 0
        ask = np.flatnonzero(~(lasting[idx] & alive[nn[idx]]))  # positions in idx
        if len(ask) and excess > budget and len(idx) >= 3:  # more rounds to come: learn what lasts
            d, j = tree.query(Xs[idx[ask]], k=3)
            last = (j[:, 0] == ask) & (d[:, 1] > 0.0) & (d[:, 1] < d[:, 2])
            got = ask[last]
            nn_d[idx[got]], nn[idx[got]], lasting[idx[got]] = d[last, 1], idx[j[last, 1]], True
            ask = ask[~last]
        if len(ask):
            d, j = tree.query(Xs[idx[ask]], k=2)
            nn_d[idx[ask]], nn[idx[ask]], lasting[idx[ask]] = d[:, 1], idx[j[:, 1]], False
        # the pairs in plain Python lists: this loop ran on numpy scalars at ~5 ms a call
        order = np.argsort(nn_d[idx], kind="stable")
        first, second = idx[order].tolist(), nn[idx[order]].tolist()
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


def make_regressor(kind: str, params: ModelParams) -> PolynomialModel | RBFModel:
    """An unfitted regressor of `kind` ("poly" or "rbf") configured by `params`."""
    if kind == "poly":
        return PolynomialModel(params.max_degree, params.min_improvement, params.patience,
                               params.validation_every, params.max_terms_fraction)
    if kind == "rbf":
        return RBFModel(params.rbf_smoothing, params.max_centers, params.rbf_degree, params.trim)
    raise ModelError(f"unknown model kind {kind!r}; use one of {', '.join(MODEL_KINDS)}")


@dataclass(eq=False)
class PredictionModel:
    """Prediction model (id_p, S~, M~, m) of Def. 6.6, with its training data and error history.

    Training rows are [input feature values..., motor values at `actuators`...], targets the next
    value of `target` (unwrapped to within pi of the current value for angular features).

    When the target is among the inputs (always, for the models the manager makes) the regressor
    learns the change y - x_target and m(x) = x_target + regressor(x) (our choice: Def. 6.6's m
    is the same function, but the effect of one 0.1 s command is a few centimetres against a
    range of metres, and a regressor of the next value itself learned persistence and missed the
    motors' effect; measured on the diffdrive test bed).
    """

    target: str
    """id_p: the feature predicted, e.g. "angle"."""
    inputs: tuple[str, ...]
    """S~: features of the same object used as inputs."""
    actuators: tuple[int, ...]
    """M~: indices of the motor components used as inputs."""
    kind: str
    """Regression kind m: "poly" (Eq. 7.7) or "rbf" (Eq. 7.8)."""
    params: ModelParams = field(default_factory=ModelParams)
    """Parameters of scoring, interest signals, training and the regressor."""

    def __post_init__(self) -> None:
        p = self.params
        width = len(self.inputs) + len(self.actuators)
        self._X, self._y, self._n = np.empty((0, width)), np.empty(0), 0  # grown by doubling
        self.errors: deque[float] = deque(maxlen=p.score_window)
        """|prediction error| of the last score_window scored predictions."""
        self.regressor: PolynomialModel | RBFModel | None = None
        self.pending = 0
        """Training samples added since the last fit (the last `pending` rows of X, y)."""
        self.angular = self.target in p.angular
        self._target_col = self.inputs.index(self.target) if self.target in self.inputs else None
        make_regressor(self.kind, p)  # fail early on an unknown kind

    @property
    def X(self) -> np.ndarray:
        """Training inputs in time order, one row per sample (a view); `fit` trims them to
        max_samples."""
        return self._X[:self._n]

    @property
    def y(self) -> np.ndarray:
        """Training targets, one per row of `X` (a view)."""
        return self._y[:self._n]

    def _append(self, X: np.ndarray, y: np.ndarray) -> None:
        need = self._n + len(y)
        if need > len(self._y):
            cap = max(need, 2 * len(self._y), 64)
            grown_X, grown_y = np.empty((cap, self._X.shape[1])), np.empty(cap)
            grown_X[:self._n], grown_y[:self._n] = self.X, self.y
            self._X, self._y = grown_X, grown_y
        self._X[self._n:need], self._y[self._n:need] = X, y
        self._n = need

    @property
    def name(self) -> str:
        """A readable identifier, e.g. "angle<-angle,distance|m0,m1:rbf"."""
        motors = ",".join(f"m{a}" for a in self.actuators)
        return f"{self.target}<-{','.join(self.inputs)}|{motors}:{self.kind}"

    @property
    def fitted(self) -> bool:
        return self.regressor is not None

    @property
    def degree(self) -> int | None:
        """Polynomial degree of the current fit, None for an RBF or before the first fit."""
        return getattr(self.regressor, "degree", None)

    def predict(self, features: Mapping[str, np.ndarray | float], motor: np.ndarray) -> np.ndarray:
        """Next value of `target` for k candidate commands, shape (k,).

        `features` are the object's current values (scalars broadcast, or arrays of shape (k,));
        `motor` is (k, n_motor) or (n_motor,) over the robot's full motor vector, of which the
        model uses the columns `actuators`.
        """
        motor = np.atleast_2d(np.asarray(motor, dtype=float))
        k = len(motor)
        cols = [np.broadcast_to(np.asarray(features[f], dtype=float), (k,)) for f in self.inputs]
        X = np.column_stack([*cols, motor[:, list(self.actuators)]])
        return self._predict(X)

    def _raw(self, X: np.ndarray) -> np.ndarray:
        out = self.regressor.predict(X)
        return out if self._target_col is None else X[:, self._target_col] + out

    def _predict(self, X: np.ndarray) -> np.ndarray:
        if self.regressor is None:
            raise ModelError(f"{self.name}: predict before the model was fitted")
        out = self._raw(X)
        return wrap(out) if self.angular else out

    def score(self) -> float:
        """Eq. 6.8: n / sum of squared errors of the last n predictions; 0.0 before any."""
        if not self.errors:
            return 0.0
        sse = float(np.sum(np.square(self.errors)))
        return len(self.errors) / max(sse, self.params.score_floor)

    @property
    def due(self) -> bool:
        """A (re)fit is due: min_samples reached before the first fit, refit_every new samples after."""
        p = self.params
        return self.pending >= p.refit_every if self.fitted else self._n >= p.min_samples

    def experience(self, X: np.ndarray, y_next: np.ndarray, before: np.ndarray,
                   refit: bool = True) -> int:
        """Score and learn from experiences (rows X, next target values, current target values).

        Fitted: each row's prediction error is recorded (Eq. 6.8) and the row is trained on if it
        surprises or is a mistake (§6.2.2.2). Not fitted: every row is trained on. With `refit`,
        fits when `due`. Returns the number of rows taken into the training set.
        """
        X, y, before = (np.asarray(a, dtype=float) for a in (X, y_next, before))
        if self.angular:
            y = before + wrap(y - before)
        if self.regressor is None:
            take = np.ones(len(y), dtype=bool)
        else:
            raw = self._raw(X)
            err = np.abs(wrap(raw - y) if self.angular else raw - y)
            # np.mean of the deque, bit for bit (the same pairwise sum, one division), 5x faster
            n_err = len(self.errors)
            mean = float(np.add.reduce(np.fromiter(self.errors, float, n_err))) / n_err if n_err else math.inf
            surprise = err > self.params.surprise_factor * mean
            mistake = np.sign(raw - before) * np.sign(y - before) < 0
            take = surprise | mistake
            self.errors.extend(err.tolist())
        self._append(X[take], y[take])
        self.pending += int(take.sum())
        if refit and self.due:
            self.fit()
        return int(take.sum())

    def fit(self) -> None:
        """Trim the training set to max_samples samples (`trim`) and fit a fresh regressor.

        Trimming only here keeps the data of the current fit a prefix of X, y (all but the last
        `pending` rows), so a checkpoint can restore the very same fit.
        """
        if not self._n:
            raise ModelError(f"{self.name}: no training data to fit")
        p = self.params
        if self._n > p.max_samples:
            if p.trim == "recent":
                keep = np.arange(self._n - p.max_samples, self._n)
            else:
                keep = thin(self.X, p.max_samples, int(p.keep_recent * p.max_samples))
            self._X[:len(keep)], self._y[:len(keep)] = self.X[keep], self.y[keep]
            self._n = len(keep)
        self._fit_prefix(self._n)

    def _fit_prefix(self, n: int) -> None:
        X, y = self._X[:n].copy(), self._y[:n].copy()  # the regressor may keep what it is given
        if self._target_col is not None:
            y = y - X[:, self._target_col]
        self.regressor = make_regressor(self.kind, self.params).fit(X, y)
        self.pending = self._n - n

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data: identity, training set, error history, fit state."""
        return {"target": self.target, "inputs": list(self.inputs), "actuators": list(self.actuators),
                "kind": self.kind, "X": self.X.tolist(), "y": self.y.tolist(),
                "errors": list(self.errors), "pending": self.pending, "fitted": self.fitted}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], params: ModelParams) -> PredictionModel:
        """The model of `to_dict`, refitted on its training data if it was fitted."""
        try:
            m = cls(data["target"], tuple(data["inputs"]), tuple(int(a) for a in data["actuators"]),
                    data["kind"], params)
            X = np.array([[float(v) for v in r] for r in data["X"]], dtype=float)
            y = np.array([float(v) for v in data["y"]], dtype=float)
            if X.size == 0:
                X = X.reshape(0, m._X.shape[1])
            if X.ndim != 2 or X.shape != (len(y), m._X.shape[1]):
                raise ValueError(f"X is {X.shape} for {len(y)} targets of {m._X.shape[1]} inputs")
            m._append(X, y)
            m.errors.extend(float(v) for v in data["errors"])
            fitted, m.pending = bool(data["fitted"]), int(data["pending"])
        except (KeyError, TypeError, ValueError) as e:
            raise ModelError(f"prediction model checkpoint is malformed: {e!r}") from e
        if fitted:
            if not 0 <= m.pending < len(m.y):
                raise ModelError(f"prediction model checkpoint: pending {m.pending} of {len(m.y)} samples")
            m._fit_prefix(len(m.y) - m.pending)
        return m


class ModelManager:
    """§6.2.2: creates models per new feature, updates them by interest signals, scores them."""

    def __init__(self, params: ModelParams | None = None) -> None:
        self.params = params or ModelParams()
        self.n_motor: int | None = None
        """Motor components, fixed by the first `observe`."""
        self._models: dict[str, list[PredictionModel]] = {}
        self.own_features: tuple[str, ...] = ()
        """Names of the robot's own motion features that models take as inputs (sorted)."""

    @property
    def targets(self) -> tuple[str, ...]:
        """Features that have models, in the order they were first perceived."""
        return tuple(self._models)

    def models(self, target: str) -> list[PredictionModel]:
        """All competing models of `target` (empty if the feature was never perceived)."""
        return list(self._models.get(target, ()))

    def _generate(self, target: str, object_features: Sequence[str],
                  own_features: Sequence[str] = ()) -> None:
        """§6.2.2.2: input sets {f}, all features of the object (and those plus the robot's own
        motion, if any), all actuators, x kinds."""
        others = tuple(sorted(set(object_features) - {target}))
        input_sets = [(target,)] + ([(target, *others)] if others else [])
        if own_features:
            input_sets.append((target, *others, *sorted(own_features)))
        actuators = tuple(range(self.n_motor or 0))
        self._models[target] = [PredictionModel(target, s, actuators, kind, self.params)
                                for s in input_sets for kind in self.params.kinds]

    def observe(self, prev: Mapping[str, Mapping[str, float]], motor: Sequence[float],
                current: Mapping[str, Mapping[str, float]],
                own: Mapping[str, float] | None = None) -> None:
        """One experience (S(t-1), M(t-1), S(t)) (§6.2.2.2); maps are object id -> {feature: value}.

        `own` is the robot's own measured motion at t-1 (feature name -> value, names distinct
        from the objects' features, e.g. "self.w"): inputs of every object's models, never a
        target."""
        own = dict(own or {})
        if own and not self.own_features:
            self.own_features = tuple(sorted(own))
        motor = np.asarray(motor, dtype=float).ravel()
        if self.n_motor is None:
            self.n_motor = len(motor)
        elif len(motor) != self.n_motor:
            raise ModelError(f"motor has {len(motor)} components, the models were made for {self.n_motor}")
        objects = [o for o in current if o in prev]
        for o in objects:
            for f in current[o]:
                if f not in self._models:
                    self._generate(f, tuple(current[o]), tuple(own))
        before_of = {o: {**prev[o], **own} for o in objects}
        shared: dict[tuple, tuple[np.ndarray, ...] | None] = {}  # models of one input set share rows
        for target, models in self._models.items():
            for m in models:
                key = (target, m.inputs, m.actuators)
                if key not in shared:
                    shared[key] = self._rows(target, m, objects, before_of, current, motor)
                if shared[key] is not None:
                    m.experience(*shared[key], refit=False)
        # at most max_refits fits per call, so one control tick never pays for many: models never
        # fitted first (they cannot predict yet), then the ones with the most new samples
        due = [m for ms in self._models.values() for m in ms if m.due]
        due.sort(key=lambda m: (m.fitted, -m.pending))
        for m in due[:self.params.max_refits]:
            m.fit()

    @staticmethod
    def _rows(target: str, m: PredictionModel, objects: Sequence[str],
              before_of: Mapping[str, Mapping[str, float]],
              current: Mapping[str, Mapping[str, float]],
              motor: np.ndarray) -> tuple[np.ndarray, ...] | None:
        """(X, next target values, current target values) of the finite experiences of m's
        input set, one row per object; None if there is none."""
        rows, y, before = [], [], []
        for o in objects:
            p, c = before_of[o], current[o]
            if target not in c or any(f not in p for f in m.inputs):
                continue
            row = [p[f] for f in m.inputs]
            row.extend(motor[a] for a in m.actuators)
            rows.append(row)
            y.append(c[target])
            before.append(p[target] if target in p else math.nan)
        if not rows:
            return None
        X, y_arr, b = np.array(rows), np.array(y), np.array(before)
        ok = np.isfinite(X).all(axis=1) & np.isfinite(y_arr) & np.isfinite(b)
        return (X[ok], y_arr[ok], b[ok]) if ok.any() else None

    def best(self, target: str) -> PredictionModel | None:
        """m_best of Eq. 6.11: the fitted model of `target` with the highest score (first on ties)."""
        fitted = [m for m in self._models.get(target, ()) if m.fitted]
        return max(fitted, key=lambda m: m.score()) if fitted else None

    def status(self) -> dict[str, Any]:
        """Per target: the best model's kind, degree, score, inputs and size, and every model's score."""
        out: dict[str, Any] = {}
        for target, models in self._models.items():
            m = self.best(target)
            out[target] = {
                "kind": m.kind if m else None, "degree": m.degree if m else None,
                "score": m.score() if m else 0.0, "inputs": list(m.inputs) if m else [],
                "samples": len(m.y) if m else 0,
                "scores": {x.name: x.score() for x in models},
            }
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data: params, motor size, every model with its data and error history."""
        return {"version": FORMAT_VERSION, "params": self.params.to_dict(), "n_motor": self.n_motor,
                "own_features": list(self.own_features),
                "models": [m.to_dict() for ms in self._models.values() for m in ms]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ModelManager:
        """The manager of `to_dict`; fitted models are refitted on their training data."""
        if data.get("version") != FORMAT_VERSION:
            raise ModelError(f"model checkpoint version {data.get('version')!r}; expected {FORMAT_VERSION}")
        manager = cls(ModelParams.from_dict(dict(data["params"])))
        manager.n_motor = data["n_motor"]
        manager.own_features = tuple(data.get("own_features", ()))
        for d in data["models"]:
            m = PredictionModel.from_dict(d, manager.params)
            manager._models.setdefault(m.target, []).append(m)
        return manager
