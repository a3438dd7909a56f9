"""The skill layer (§6.1): exploration by motor babbling, exploitation of requested skills.

One `SkillLayer` per robot joins the skill manager (which skills, how interesting, how reliable),
the model manager (how the features respond to the motors) and the error minimizer (which motor
vector makes the expected next error smallest). Every control tick the robot hands in the
factored perception I_a (§6.1.3), its time and, optionally, its own measured motion
(proprioception: inputs of the models, never skill targets, see models.py); `perceive`
updates the models with the experience (S(t-1), M(t-1), S(t)) of §6.2.2.2, the
interestingness ranking (Eq. 6.6) and the extremal values that calibrate C_s and C_a (§6.2).
Then, depending on the mode:

- exploration (§6.1.1, Fig. 6.2): `explore` returns the motor vector. First pure motor babbling
  (random commands held for `babble_hold` s during `babble_seconds`), then training: the
  highest-ranked skill that is not yet reliable is bound to one random seen object (all its
  error functions on that object, as Example 6.3's approach) and run with the error
  minimizer (plus Gaussian `train_noise`, so the models keep seeing varied commands) until
  its progress function (Eq. 6.5) says success or abort, or its time limit passes;
  `rest_seconds` of babbling separate two attempts. A skill that succeeds `reliable_after`
  times in a row is reliable: all its allocations to the objects seen so far (Eq. 6.7)
  become new actions, which `pop_new_actions` hands to the strategy (§6.2.1.3).
- exploitation (§6.1.2, Fig. 6.3): the strategy `start`s one of the notified actions and
  `execute` returns the minimizer's command each tick with the skill's status
  ("running" / "success" / "failure"); the models keep learning all the time.

When to switch is the strategy's decision (§5.7); `exhausted()` tells it that every candidate
skill is reliable or given up.

Choices where the thesis is open:
- A skill's C_s and C_a are calibrated when it starts, from the extremes seen until then of
  its own objects' features.
- Reliability belongs to the unbound skill (§6.2.1.3); it is trained on one object at a time,
  since allocations like "angle of the base, distance of the object" have no common goal and
  would break every streak; once reliable, all allocations of Eq. 6.7 are notified.
- A requested skill whose goal already holds at its start (W <= C_s) does not report success
  at once but after holding it for `hold_seconds`: otherwise the strategy re-decides every
  tick and its interactions last 0.1 s (measured: 20,000 interactions in 2,000 s).
- A skill whose models are not fitted yet keeps the last command; only its time limit ends it.
  A skill whose features are not perceived fails: at once if they are missing when it starts,
  after `lost_seconds` if they go missing while it runs (a held object leaves I_a, and an
  action bound to it waited out its 30 s time limit standing still: measured on ctf1, 30 of
  the first 1,400 s). The failure is the §5.5.2 signal: the strategy learns where it is useless.
- A training attempt that would end at once (W <= C_s or W >= C_a at the start) is not made.
- The layer's time step (`step_seconds`, ours; the thesis says "the next time step" without a
  length): by default every perception (the control period, 0.1 s here). Our wheels are velocity
  motors with limited force: a turn-rate command takes 3-5 ticks to take effect, so over one
  tick the next angle and distance follow the current motion, and a command's own effect is a
  small part of the prediction. Measured on ctf1, learned skills, seed 3 at t = 505 s: the best
  one-step models predicted a spread of 0.04 rad in the next angle and 0.006 m in the next
  distance over the whole motor grid, the minimizer's one-step choice flipped between (1, -1)
  and (-1, 1) every 0.5 s, and "approach the object" covered 0.3 m of 3 m in its 30 s. With a
  longer step the models learn what a held command does over the step and the minimizer
  chooses for that span; a command is held in between.
- When a skill has succeeded (`success`): the thesis' W <= C_s ("sum", the default) lets one
  error function's tolerance be spent on another: "decrease angle + decrease distance" of the
  object has C_s = (0 + t_angle) + (d_min + t_distance), and with the angle near 0 it succeeds
  t_angle = 0.02 x 2 pi = 0.13 m short of d_min + t_distance. Measured on ctf1, learned skills
  (seeds 1-3, the approaches started more than 0.45 m from the object): 12 / 12 / 7 ended with
  the object in the jaws, 38 / 45 / 78 ended 0.4-0.7 m from it (success, the jaws 0.34 m), the
  rest by the time limit. "each" (ours) asks every error function to be within its own share.
- A skill started beyond C_a (`abort`): C_a comes from the extremes seen, so where the robot
  is farther from a goal than it ever was, W >= C_a at the start and every action on that goal
  aborts at once. Measured on ctf1, learned skills, seed 1 ("each", 0.5-s step): from 1,890 s the
  robot held the object 4.8 m from the base, at the edge of its range; the actions on the object
  failed (a held object leaves I_a), those on the base aborted at once, and it stood still for
  the remaining 3,100 s of the run. "start" (ours) aborts a run at max(C_a, W at its start + the
  tolerance's share of the ranges); "calibrated" is the thesis' reading.
- A run that makes no progress (`stall_seconds`, ours; off by default): the thesis ends a skill
  by Eq. 6.5 alone, and our time limit waited 30 s for allocations whose goals exclude each
  other ("decrease angle(yellow) + decrease distance(object)") and for the bearing of a base
  the robot stands on. With it, a requested skill fails once W has not fallen below its best
  by the tolerance's share of its features' ranges for that long (measured on ctf1, seeds 17
  and 2: the runs ending at the limit took 49 % and 27 % of pushes 20-30 before, 7 % and 0 %
  after; see docs/results/ch7-learned-stall).
- In lockstep mode there is no wall-clock budget: the minimizer's evaluation caps bound it, so
  a run is reproducible; the robot may pass a `deadline` in realtime mode.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from swarm.skill.config import SkillConfig
from swarm.skill.functions import BoundSkill, Extremes, Percept, Skill, status, success_levels, thresholds
from swarm.skill.manager import ManagerParams, SkillManager
from swarm.skill.minimizer import ErrorMinimizer, MinimizerParams
from swarm.skill.models import ModelManager, ModelParams

EXPLORATION, EXPLOITATION = "exploration", "exploitation"
RUNNING, SUCCESS, FAILURE = "running", "success", "failure"
FORMAT_VERSION = 1
STEP_SLACK = 1e-6
"""Seconds by which a step may end early, so that float times on the tick grid fall on it."""


def by_object(percept: Percept) -> dict[str, dict[str, float]]:
    """I_a regrouped as object -> {feature: value} (the model manager's view)."""
    out: dict[str, dict[str, float]] = {}
    for (obj, feature), v in percept.items():
        out.setdefault(obj, {})[feature] = float(v)
    return out


class _Run:
    """One execution of a bound skill: its reference perception, thresholds and start time."""

    def __init__(self, action: BoundSkill, ref: Percept, t0: float, c_s: float, c_a: float,
                 hold: float = 0.0, lost: float = np.inf,
                 levels: tuple[float, ...] | None = None) -> None:
        self.action, self.ref, self.t0, self.c_s, self.c_a = action, dict(ref), float(t0), c_s, c_a
        self.levels = levels
        """Per error function its success level (`success = "each"`), or None (W <= C_s)."""
        known = all(k in ref for k in action.keys)
        self.hold = hold if known and self.succeeded(ref) else 0.0
        self.lost = lost
        self.seen = self.t0 if known else -np.inf
        """When the skill's features were last all perceived."""
        self.stall: float | None = None
        """Seconds without progress after which the run fails (`skill.stall_seconds`), or None."""
        self.margin = 0.0
        """The progress that counts: W below its best so far by more than this."""
        self._best, self._t_best = np.inf, self.t0

    def succeeded(self, percept: Percept) -> bool:
        """The skill's goal holds at `percept` (Eq. 6.5's W <= C_s, or every error at its level)."""
        if self.levels is None:
            return self.action.W(self.ref, percept) <= self.c_s
        return all(e <= lv for e, lv in zip(self.action.errors(self.ref, percept), self.levels))

    def status(self, percept: Percept, t: float, time_limit: float) -> str:
        if all(k in percept for k in self.action.keys):
            self.seen = t
            if self.c_a == np.inf:  # not calibrated (no extremes yet): only the limits end it
                return FAILURE if t - self.t0 > time_limit else RUNNING
            w = self.action.W(self.ref, percept)
            s = status(w, self.c_s, self.c_a)
            if self.levels is not None and s != FAILURE:
                s = SUCCESS if self.succeeded(percept) else RUNNING
            if s == FAILURE or (s == SUCCESS and t - self.t0 >= self.hold):
                return s
            if self.stall is not None:
                if w < self._best - self.margin:
                    self._best, self._t_best = w, t
                elif s == RUNNING and t - self._t_best > self.stall:
                    return FAILURE
        elif t - self.seen > self.lost:
            return FAILURE
        return FAILURE if t - self.t0 > time_limit else RUNNING


class SkillLayer:
    """§6: skills learned by motor babbling and executed by error minimization."""

    def __init__(self, config: SkillConfig | None = None, n_actuators: int = 2) -> None:
        self.config = c = config or SkillConfig()
        self.relative: bool | str = {"range": False, "value": True}.get(c.tolerance_of, c.tolerance_of)
        """C_s from the extremal value itself at a non-zero "decrease" goal (`thresholds`)."""
        self.n_actuators = int(n_actuators)
        self.manager = SkillManager(ManagerParams.from_config(c))
        self.models = ModelManager(ModelParams.from_config(c))
        self.minimizer = ErrorMinimizer(MinimizerParams.from_config(c, self.n_actuators))
        self.extremes = Extremes()
        self.mode = EXPLORATION
        self.actions: list[BoundSkill] = []
        self._new: list[BoundSkill] = []
        self.objects_seen: list[str] = []
        self._prev: Percept | None = None
        self._own: dict[str, float] = {}
        """The robot's own measured motion at the last perception (model inputs)."""
        self._motor = np.zeros(self.n_actuators)
        self._next_step = -np.inf
        self._due = True
        """Whether the last perception began a step (`step_seconds`): only then a new command."""
        self._t_start: float | None = None
        self._hold_until = -np.inf
        self._rest_until = -np.inf
        self._training: _Run | None = None
        self._running: _Run | None = None
        self.attempts = 0
        self.successes = 0

    # -- every tick -----------------------------------------------------------------------------
    def perceive(self, percept: Percept, t: float, own: dict[str, float] | None = None) -> None:
        """Learn from the last tick: models (§6.2.2.2), ranking (Eq. 6.6), extremes (§6.2).

        `own` is the robot's own measured motion now (e.g. {"self.v": ..., "self.w": ...})."""
        if self._t_start is None:
            self._t_start = float(t)
        self._due = t >= self._next_step
        if not self._due:  # within a step: the command holds, nothing is learned (step_seconds)
            return
        if self.config.step_seconds > 0.0:
            self._next_step = float(t) + self.config.step_seconds - STEP_SLACK
        if self._prev is not None:
            self.models.observe(by_object(self._prev), self._motor, by_object(percept), self._own)
        self._own = {k: float(v) for k, v in (own or {}).items()}
        self.manager.observe(percept)
        self.extremes.update(percept)
        for obj in sorted({o for o, _ in percept}):
            if obj not in self.objects_seen:
                self.objects_seen.append(obj)
        self._prev = dict(percept)

    def _set(self, motor: np.ndarray) -> np.ndarray:
        self._motor = np.clip(np.asarray(motor, dtype=float), -1.0, 1.0)
        return self._motor.copy()

    def command(self, action: BoundSkill, run: _Run, percept: Percept,
                deadline: Callable[[], bool] | None = None,
                own: dict[str, float] | None = None) -> np.ndarray | None:
        """M(t) of Eq. 6.13 for `action` at `percept` (and own motion, default: the last
        perceived), or None if it cannot be predicted yet."""
        if not all(k in percept for k in action.keys):
            return None
        own = self._own if own is None else own
        feats = {obj: {**f, **own} for obj, f in by_object(percept).items()}
        predictors = {}
        for obj, feature in action.keys:
            model = self.models.best(feature)
            if model is None or any(i not in feats[obj] for i in model.inputs):
                return None
            predictors[(obj, feature)] = model

        def expected_error(m: np.ndarray) -> np.ndarray:
            pred = {key: model.predict(feats[key[0]], m) for key, model in predictors.items()}
            return action.W_predicted(run.ref, pred)

        return self.minimizer.minimize(expected_error, deadline=deadline, start=self._motor).motor

    def plan(self, action: BoundSkill, percept: Percept,
             own: dict[str, float] | None = None) -> np.ndarray | None:
        """M(t) that `action` started at `percept` would command there (pictures like Fig. 7.5),
        with the robot's own motion `own` (default: standing still, every own feature 0); None if
        it cannot be calibrated or predicted yet. Changes nothing."""
        run = self._run(action, percept, 0.0)
        still = {k: 0.0 for k in self.models.own_features} if own is None else own
        return None if run is None else self.command(action, run, percept, own=still)

    # -- exploration (§6.1.1) -------------------------------------------------------------------
    def explore(self, percept: Percept, t: float, rng: np.random.Generator) -> np.ndarray:
        """The motor vector of one exploration tick: babbling, or training the top-ranked skill."""
        c = self.config
        if not self._due:
            return self._motor.copy()
        babbling = self.explored_for(t) < c.babble_seconds or t < self._rest_until
        if self._training is None and not babbling:
            self._training = self._begin_training(percept, t, rng)
        if self._training is None:
            if t >= self._hold_until:
                self._hold_until = t + c.babble_hold
                return self._set(rng.uniform(-1.0, 1.0, self.n_actuators))
            return self._set(self._motor)
        run = self._training
        outcome = run.status(percept, t, c.skill_time_limit)
        if outcome != RUNNING:
            self._end_training(run, outcome == SUCCESS, t)
            return self._set(rng.uniform(-1.0, 1.0, self.n_actuators))
        m = self.command(run.action, run, percept)
        if m is None:
            return self._set(self._motor)
        return self._set(m + rng.normal(0.0, c.train_noise, self.n_actuators))

    def _begin_training(self, percept: Percept, t: float, rng: np.random.Generator) -> _Run | None:
        skill = self.manager.next_to_train()
        if skill is None:
            return None
        visible = sorted({o for o, _ in percept})
        options = [a for a in self.manager.bind(skill, visible) if len(set(a.objects)) == 1]
        if not options:
            return None
        action = options[int(rng.integers(len(options)))]
        run = self._run(action, percept, t)
        if run is None or run.succeeded(percept) or not action.W(percept, percept) < run.c_a:
            self._rest_until = t + self.config.rest_seconds
            return None
        return run

    def _end_training(self, run: _Run, success: bool, t: float) -> None:
        self.attempts += 1
        self.successes += bool(success)
        if self.manager.record(run.action.skill, success):
            for action in self.manager.bind(run.action.skill, self.objects_seen):
                if action not in self.actions:
                    self.actions.append(action)
                    self._new.append(action)
        self._training = None
        self._rest_until = t + self.config.rest_seconds

    def _run(self, action: BoundSkill, percept: Percept, t: float) -> _Run | None:
        try:
            c_s, c_a = thresholds(action, self.extremes, self.config.tolerance, self.relative)
        except ValueError:
            return None  # a feature's range is not known yet
        levels = (success_levels(action, self.extremes, self.config.tolerance, self.relative)
                  if self.config.success == "each" else None)
        if self.config.abort == "start" and all(k in percept for k in action.keys):
            c_a = max(c_a, action.W(percept, percept) + self._range_share(action))
        return _Run(action, percept, t, c_s, c_a, self.config.hold_seconds, self.config.lost_seconds,
                    levels)

    def _range_share(self, action: BoundSkill) -> float:
        """The tolerance's share of the ranges of `action`'s features (known: the action is
        calibrated): how far W may rise before "start" aborts, and must fall to count as
        progress for `stall_seconds`."""
        return self.config.tolerance * sum(
            hi - lo for lo, hi in (self.extremes.range(e.feature, o)
                                   for e, o in zip(action.skill.errors, action.objects)))

    def satisfied(self, percept: Percept) -> np.ndarray:
        """Per notified action: whether its goal holds at `percept` already (its features all
        perceived and calibrated, and every error at its success level, Eq. 6.5)."""
        out = np.zeros(len(self.actions), dtype=bool)
        for i, action in enumerate(self.actions):
            if all(k in percept for k in action.keys):
                run = self._run(action, percept, 0.0)
                out[i] = run is not None and run.succeeded(percept)
        return out

    def pop_new_actions(self) -> list[BoundSkill]:
        """Actions notified since the last call (§6.2.1.3); their index is their place in `actions`."""
        new, self._new = self._new, []
        return new

    def exhausted(self) -> bool:
        """Every candidate skill is reliable or given up: exploration has nothing left to learn."""
        return self.manager.exhausted()

    def explored_for(self, t: float) -> float:
        """Seconds since the first perception."""
        return 0.0 if self._t_start is None else float(t) - self._t_start

    def exploit(self) -> None:
        """The strategy takes control (§5.7): from now on it requests the skills."""
        self.mode = EXPLOITATION
        self._training = None

    # -- exploitation (§6.1.2) ------------------------------------------------------------------
    def start(self, action: int, percept: Percept, t: float) -> None:
        """Begin action `action` (an index into `actions`) from this perception."""
        if not 0 <= action < len(self.actions):
            raise IndexError(f"action {action} is not one of the {len(self.actions)} notified skills")
        bound = self.actions[action]
        self._running = run = self._run(bound, percept, t) or _Run(
            bound, percept, t, 0.0, np.inf, lost=self.config.lost_seconds)
        if self.config.stall_seconds is not None and run.c_a < np.inf:
            run.stall, run.margin = self.config.stall_seconds, self._range_share(bound)

    def execute(self, percept: Percept, t: float,
                deadline: Callable[[], bool] | None = None) -> tuple[np.ndarray, str]:
        """(M(t), status) of the running action for this tick (§6.2.3, Eq. 6.5)."""
        run = self._running
        if run is None:
            raise RuntimeError("execute() before start()")
        c = self.config
        limit = c.skill_time_limit if c.run_time_limit is None else c.run_time_limit
        outcome = run.status(percept, t, limit)
        if outcome != RUNNING:  # the run stays: asked again, it answers again (as a manual skill)
            return self._set(np.zeros(self.n_actuators)), outcome
        if not self._due:
            return self._motor.copy(), RUNNING
        m = self.command(run.action, run, percept, deadline)
        return self._set(self._motor if m is None else m), RUNNING

    # -- telemetry and checkpoints ----------------------------------------------------------------
    def status(self) -> dict[str, float]:
        """Numbers for the robot status: mode, skills, and per predicted feature the kind of the
        best model (1 = RBF, 0 = polynomial, -1 = none yet), its degree and its score (Eq. 6.8)."""
        out = {
            "exploring": float(self.mode == EXPLORATION),
            "skills_reliable": float(len(self.manager.reliable)),
            "actions": float(len(self.actions)), "skill_attempts": float(self.attempts),
            "skill_successes": float(self.successes),
        }
        for target in self.config.features:
            best = self.models.best(target)
            out[f"model_{target}_rbf"] = -1.0 if best is None else float(best.kind == "rbf")
            out[f"model_{target}_score"] = 0.0 if best is None else float(best.score())
        return out

    def to_dict(self) -> dict[str, Any]:
        """Everything learned, as plain JSON-able data."""
        return {
            "version": FORMAT_VERSION, "mode": self.mode, "config": self.config.to_dict(),
            "manager": self.manager.to_dict(), "models": self.models.to_dict(),
            "extremes": self.extremes.to_dict(), "objects_seen": list(self.objects_seen),
            "actions": [_action_to_dict(a) for a in self.actions],
            "attempts": self.attempts, "successes": self.successes,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], n_actuators: int = 2) -> SkillLayer:
        """The layer of `to_dict` (a restarted robot continues from it)."""
        if data.get("version") != FORMAT_VERSION:
            raise ValueError(f"skill checkpoint version {data.get('version')!r}; expected {FORMAT_VERSION}")
        layer = cls(SkillConfig.from_dict(data["config"]), n_actuators)
        layer.mode = data["mode"]
        layer.manager = SkillManager.from_dict(data["manager"])
        layer.models = ModelManager.from_dict(data["models"])
        layer.extremes = Extremes.from_dict(data["extremes"])
        layer.objects_seen = list(data["objects_seen"])
        layer.actions = [_action_from_dict(a) for a in data["actions"]]
        layer.attempts, layer.successes = int(data["attempts"]), int(data["successes"])
        return layer


def _action_to_dict(a: BoundSkill) -> dict[str, Any]:
    return {"errors": [[e.feature, e.control, e.delta] for e in a.skill.errors],
            "objects": list(a.objects)}


def _action_from_dict(d: dict[str, Any]) -> BoundSkill:
    from swarm.skill.functions import ErrorFunction

    skill = Skill(tuple(ErrorFunction(f, c, float(delta)) for f, c, delta in d["errors"]))
    return BoundSkill(skill, tuple(d["objects"]))
