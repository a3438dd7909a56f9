"""What one skill tick costs (STYLE.md rule 12): the error minimizer of §6.2.3 on learned models.

The layer reads no clock, so the caller hands in the timer:

    import time
    from swarm.skill.bench import bench_skill
    bench_skill(timer=time.perf_counter)

The workload: the diffdrive test bed (swarm/skill/diffdrive.py) babbles ~300 random commands;
two prediction models (Def. 6.6) are fitted on them, m_angle and m_distance: (angle, distance,
v, w) of "object" -> its next angle and next distance, each the project's `RBFModel`
(swarm/skill/models.py: multiquadric, smoothing 1e-3, §7.3, range-scaled inputs). The next
angle is taken unwrapped around the current one (see `_babble`), so the objective is smooth but
for the kinks of |.|. Then the skill "decrease angle + decrease distance to object" (Example
6.3, control function Eq. 6.1) runs for `ticks` control ticks; each tick builds
expected_error(M) = |m_angle(I_c, M)| + |m_distance(I_c, M)| (Eq. 6.10-6.13, I_c fixed) and
calls the minimizer, and the robot drives with its answer. The robot is put somewhere else when
it reaches the object (distance < `_SUCCESS` m) or after `_EPISODE` ticks, so the expected
error stays away from 0 and the relative gap below stays meaningful.

Timed per tick: building the objective plus `ErrorMinimizer.minimize` (all model evaluations
included). Not timed: on the same objective, `unbounded` (dense grid + COBYLA to convergence from
several starts and from the budgeted answer, so it is never worse), the reference for the gap
(bounded - unbounded) / max(|unbounded|, tiny).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from swarm.skill.diffdrive import DiffDrive, DiffDriveParams, wrap_angle
from swarm.skill.minimizer import ErrorMinimizer, MinimizerParams, unbounded
from swarm.skill.models import RBFModel

_TARGET = "object"
_SAMPLES = 300
_BABBLE_EPISODE = 30
_SUCCESS = 0.3
_EPISODE = 150
_TINY = 1e-9


def _babble(robot: DiffDrive, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(angle, distance, v, w) -> (next angle, next distance) of the target under random commands."""
    xs, ys = [], []
    percept = robot.reset(rng)
    for k in range(_SAMPLES):
        if k and k % _BABBLE_EPISODE == 0:
            percept = robot.reset(rng)
        motor = rng.uniform(-1.0, 1.0, 2)
        nxt = robot.step(motor)
        xs.append((percept[(_TARGET, "angle")], percept[(_TARGET, "distance")], *motor))
        # The next angle unwrapped around the current one (a + wrap(a' - a)): the wrapped value
        # jumps from -pi to pi behind the robot, and an RBF fitted across that jump predicts a
        # steep false zero crossing there, a narrow valley of |angle'| no budgeted search finds.
        a = percept[(_TARGET, "angle")]
        ys.append((a + wrap_angle(nxt[(_TARGET, "angle")] - a), nxt[(_TARGET, "distance")]))
        percept = nxt
    return np.asarray(xs), np.asarray(ys)


def bench_skill(seed: int = 0, *, timer: Callable[[], float], ticks: int = 300,
                budget_s: float | None = None, params: MinimizerParams | None = None) -> dict:
    """Median/p99 ms per tick, evaluations and the gap to the unbounded optimum (module docstring).

    `budget_s` None runs in lockstep (evaluation caps only); otherwise each tick gets a
    deadline of `budget_s` seconds measured with `timer`.
    """
    rng = np.random.default_rng(seed)
    world = DiffDriveParams(noise=0.02)
    robot = DiffDrive(world)
    x, y = _babble(robot, rng)
    m_angle = RBFModel(smoothing=1e-3, max_centers=_SAMPLES).fit(x, y[:, 0])
    m_distance = RBFModel(smoothing=1e-3, max_centers=_SAMPLES).fit(x, y[:, 1])
    minimizer = ErrorMinimizer(params)

    times, evaluations, gaps, stages, deadline_hits, cobyla_runs = [], [], [], [], 0, 0
    percept = robot.reset(rng)
    motor = np.zeros(2)
    since_reset = 0
    for _ in range(ticks):
        t0 = timer()
        fixed = np.array([percept[(_TARGET, "angle")], percept[(_TARGET, "distance")]])

        def expected_error(m: np.ndarray, fixed: np.ndarray = fixed) -> np.ndarray:
            inputs = np.hstack([np.broadcast_to(fixed, (len(m), 2)), m])
            return np.abs(m_angle.predict(inputs)) + np.abs(m_distance.predict(inputs))

        deadline = None if budget_s is None else (lambda t0=t0: timer() - t0 > budget_s)
        result = minimizer.minimize(expected_error, deadline=deadline, start=motor)
        times.append(timer() - t0)
        evaluations.append(result.evaluations)
        stages.append(result.stage)
        deadline_hits += result.stopped_by_deadline
        cobyla_runs += result.cobyla_evaluations > 0

        reference = unbounded(expected_error, result.motor, bounds=minimizer.params.bounds)
        gaps.append((result.expected_error - reference.expected_error)
                    / max(abs(reference.expected_error), _TINY))

        motor = result.motor
        percept = robot.step(motor)
        since_reset += 1
        if percept[(_TARGET, "distance")] < _SUCCESS or since_reset >= _EPISODE:
            percept, motor, since_reset = robot.reset(rng), np.zeros(2), 0

    ms = np.asarray(times) * 1e3
    gap = np.asarray(gaps)
    ev = np.asarray(evaluations)
    return {
        "ticks": int(ticks),
        "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
        "mean_ms": float(ms.mean()), "max_ms": float(ms.max()),
        "evaluations_median": float(np.median(ev)), "evaluations_max": int(ev.max()),
        "gap_median": float(np.median(gap)), "gap_p95": float(np.percentile(gap, 95)),
        "gap_max": float(gap.max()), "within_5pct": float(np.mean(gap <= 0.05)),
        "stages": {s: stages.count(s) for s in ("grid", "fine", "cobyla", "fallback")},
        "cobyla_ran": int(cobyla_runs), "stopped_by_deadline": int(deadline_hits),
    }
