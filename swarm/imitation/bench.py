"""What recognising one observed stretch costs (issue target: <= 20 ms for 200 observations, 20
regions, 8 skills).

The layer reads no clock, so the caller hands in the timer:

    import time
    from swarm.imitation.bench import bench_imitation
    bench_imitation(timer=time.perf_counter)

The workload: an imitator whose strategy holds `stored` observations of I_s (§8.6: distance to the
closest object, its distance to the closest goal, the goal's index) in `regions` regions, with
T(s', a, s) for `skills` actions (a random Dirichlet row per tried pair, a third of the pairs
untried); 7 bases and 6 objects in view; a demonstrator that carries an object along a random
smooth path for `window` ticks while its LED drifts and then jumps. Timed:
- watching, per frame: what the imitator derives from each frame as it arrives (the Eq. 8.3-8.8
  transform into D's view, Upsilon_s and I_a of that view); paid on every tick for every robot in
  view, so not part of the recognition;
- `Imitator.understand` on the stretch: progress and votes of every skill, Eq. 8.17 likelihoods,
  the modified Viterbi, RETRIEVE, the approximated rewards of Eq. 8.29/5.11 and the episodes;
- `recognize` alone on the same arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from swarm.imitation.config import ImitationConfig
from swarm.imitation.imitator import Body, Goal, Imitator, progress_matrix
from swarm.imitation.recognize import StrategyView, recognize
from swarm.imitation.votes import votes
from swarm.imitation.window import Frame, Window
from swarm.preprocess import collect_observation, factored_perception
from swarm.protocol import Perception, SeenBase, SeenObject, SeenRobot, SelfState
from swarm.skill.functions import BoundSkill, ErrorFunction, Skill

_APPROACH = Skill((ErrorFunction("distance", "decrease"),))


def _view(rng: np.random.Generator, stored: int, regions: int, skills: int) -> StrategyView:
    obs = np.column_stack([rng.uniform(0, 6, stored), rng.uniform(0, 8, stored),
                           rng.integers(0, 7, stored).astype(float)])
    centres = obs[rng.choice(stored, regions, replace=False)]
    labels = np.argmin(((obs[:, None, :] - centres[None]) ** 2).sum(axis=2), axis=1)
    present = tuple(sorted(set(labels.tolist())))
    T = rng.dirichlet(np.full(len(present), 0.3), size=(skills, len(present)))
    untried = rng.random((skills, len(present))) < 1 / 3
    T[untried] = 1.0 / len(present)
    return StrategyView(present, obs, labels, np.ones(3), T)


def _frames(rng: np.random.Generator, n: int, bases: list[str]) -> list[Frame]:
    base_xy = rng.uniform(-4, 4, (len(bases), 2))
    objects_xy = rng.uniform(-4, 4, (6, 2))
    heading, pos = rng.uniform(-math.pi, math.pi), rng.uniform(-2, 2, 2)
    frames = []
    for k in range(n):
        heading += rng.normal(0, 0.05)
        pos = pos + 0.03 * np.array([math.cos(heading), math.sin(heading)])
        jaw = pos + 0.28 * np.array([math.cos(heading), math.sin(heading)])
        led = -100.0 - 0.01 * k + (20.0 if k == n - 1 else 0.0)
        d = SeenRobot("d", float(pos[0]), float(pos[1]), 0.0, heading, led)
        others = tuple(SeenRobot(f"o{i}", *map(float, rng.uniform(-4, 4, 2)), 0.0, 0.0, -50.0)
                       for i in range(4))
        objs = (SeenObject(0, "cylinder", 0.12, 0.18, 1.0, 0.6, float(jaw[0]), float(jaw[1]), 0.09, 0.0),
                *(SeenObject(i + 1, "cylinder", 0.12, 0.18, 1.0, 0.6, float(x), float(y), 0.09, 0.0)
                  for i, (x, y) in enumerate(objects_xy)))
        p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=objs,
                       bases=tuple(SeenBase(b, float(x), float(y), 0.6) for b, (x, y) in zip(bases, base_xy)),
                       robots=(d, *others))
        frames.append(Frame(p.t, p, d))
    return frames


def bench_imitation(seed: int = 0, *, timer: Callable[[], float], window: int = 200, regions: int = 20,
                    skills: int = 8, stored: int = 2000, reps: int = 30) -> dict:
    """Median and p99 wall ms of one recognition (whole `understand`, and `recognize` alone)."""
    rng = np.random.default_rng(seed)
    bases = [f"b{i}" for i in range(skills - 1)]
    goals = [Goal(BoundSkill(_APPROACH, ("object",)), 0.34, 8.0),
             *(Goal(BoundSkill(_APPROACH, (b,)), 0.6, 8.0) for b in bases)]
    cfg = ImitationConfig(window=window, theta_obs=1e-9)
    imi = Imitator(cfg, "me", Body(0.22, 0.12, 0.15), 1.0, lambda p: collect_observation(p, bases, 8.0),
                   lambda p: factored_perception(p))
    view = _view(rng, stored, regions, skills)
    whole, alone, watch, traces = [], [], [], []
    w = imi.windows.setdefault("d", Window(cfg))
    imi.own.update(-50.0)
    imi.own.update(-70.0)
    for _ in range(reps):
        raw = _frames(rng, window, bases)
        t0 = timer()
        frames = [Frame(f.t, f.perception, f.demonstrator, imi._derive(f.perception, f.demonstrator))
                  for f in raw]
        watch.append((timer() - t0) / len(raw))
        for f in frames:
            w.led.update(f.demonstrator.led)
        t0 = timer()
        imi.understand("d", frames, view, goals)
        whole.append(timer() - t0)
        obs = np.array([o for o, _, _ in (f.derived for f in frames)])
        times = np.array([f.t for f in frames])
        percepts = [pc for _, pc, _ in (f.derived for f in frames)]
        v = votes(progress_matrix(goals, percepts), cfg.vote_tolerance)
        t0 = timer()
        tr = recognize(view, obs, times, v, cfg.theta_obs, cfg.k, cfg.min_trace_steps)
        alone.append(timer() - t0)
        traces.append(sum(len(t) for t in tr))
    ms = 1e3 * np.array(whole)
    ms_r = 1e3 * np.array(alone)
    return {"window": window, "regions": len(view.regions), "skills": skills, "stored": stored,
            "reps": reps, "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "recognize_median_ms": float(np.median(ms_r)), "recognize_p99_ms": float(np.percentile(ms_r, 99)),
            "transitions_median": float(np.median(traces)),
            "watch_us_per_frame": float(1e6 * np.median(watch))}
