"""The imitation process of one robot (§8.2–8.5, Fig. 8.1): watch, understand, integrate.

Fed only with what the world lets the robot perceive of the others (their pose relative to it,
within its sensor range and field of view, and their LED), never another robot's state:

1. every tick, each visible robot's window (Eq. 8.2) gets the robot's raw perception;
2. when a watched robot's well-being changes significantly, the quasi-monotonic stretch before
   the change is seen with the demonstrator's eyes (Eq. 8.3–8.8), the imitator's own skills vote
   on each step (Eq. 8.18) and RECOGNIZE (Alg. 2) explains it with the imitator's own strategy;
3. each recognised trace becomes interactions with approximated rewards (Eq. 8.29, 8.30), and
   the ones worth it are returned for import as separate episodes (Fig. 8.9).

Who may be imitated is decided by a hook (`choose`): given the ids of the robots whose change
was just seen, it returns the ids to imitate (§9 fills it; by default any visible robot).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from swarm.imitation.config import ImitationConfig
from swarm.imitation.integrate import ImportedEpisode, approximate_motivation, episode, tick_rewards
from swarm.imitation.recognize import (
    StrategyView,
    merge_action_runs,
    observation_likelihood,
    recognize,
    timeline,
)
from swarm.imitation.transform import demonstrator_view, held_object
from swarm.imitation.votes import votes
from swarm.imitation.window import Frame, Range, Window
from swarm.protocol import Perception, SeenObject, SeenRobot, SelfState
from swarm.skill.functions import BoundSkill, Percept, progress

Chooser = Callable[[Sequence[str]], Sequence[str]]

UNSEEN_HELD = 2**31 - 1
"""Object id of what a demonstrator holds out of the imitator's sight (`Imitator.demonstrator_view`)."""

LOG_SIZE = 50
"""Recognitions kept in the imitation log (knowledge checkpoint, `swarm` inspection)."""


@dataclass(frozen=True)
class Goal:
    """An action of the imitator as a goal on I_a: its bound skill and progress thresholds (Eq. 6.5)."""

    skill: BoundSkill
    c_s: float
    c_a: float
    name: str = ""
    """The action's name (for the imitation log); default the bound skill's."""
    free_gripper: bool = False
    """The imitator's own skill applies only with an empty gripper (hand-made "approach the
    nearest object" ends at once when it starts holding one), so it explains no step that the
    demonstrator starts holding an object (`ImitationConfig.applicable_votes`)."""

    @property
    def label(self) -> str:
        return self.name or self.skill.name


@dataclass(frozen=True)
class Body:
    """The imitator's own body: the gripper geometry with which it judges what another robot
    holds, and the sensor with which it judges what the other could see."""

    front: float
    depth: float
    half_span: float
    sensor_range: float = float("inf")
    fov_deg: float = 360.0


@dataclass
class Counters:
    """What the imitation did, for the robot's status."""

    attempts: int = 0
    """Significant well-being changes of a chosen demonstrator that were analysed."""
    traces: int = 0
    """Traces recognised (Eq. 8.25)."""
    imported_episodes: int = 0
    imported_interactions: int = 0
    rejected: int = 0
    """Recognised traces not imported: their approximated rewards were too small."""
    per_demonstrator: dict[str, int] = field(default_factory=dict)
    """Imported interactions per demonstrator id."""


def deictic_ids(view: Perception) -> tuple[int, int]:
    """Ids of the nearest free object ("object" of I_a) and of the held one ("held"), -1 if none."""
    held = view.self_state.holding
    free = [(o.x * o.x + o.y * o.y, o.id) for o in view.objects if o.id != held]
    return (min(free)[1] if free else -1, held)


def progress_matrix(goals: Sequence[Goal], percepts: Sequence[Percept]) -> np.ndarray:
    """f_p^a(o_first, o_t) for every observation and goal (N, A); nan where a goal's features are
    not perceived."""
    keys = {k for g in goals for k in g.skill.keys}
    values = {k: np.array([pc.get(k, np.nan) for pc in percepts], dtype=float) for k in keys}
    # I(t_i): each feature's first perceived value in the window (a "keep" goal needs one)
    ref = {k: float(v[np.argmax(np.isfinite(v))]) if np.isfinite(v).any() else np.nan
           for k, v in values.items()}
    out = np.empty((len(percepts), len(goals)))
    with np.errstate(invalid="ignore"):
        for j, g in enumerate(goals):
            if not (np.isfinite(g.c_s) and np.isfinite(g.c_a) and g.c_s < g.c_a):
                out[:, j] = np.nan
                continue
            w = g.skill.W_predicted(ref, values)
            out[:, j] = np.where(np.isfinite(w), progress(np.nan_to_num(w), g.c_s, g.c_a), np.nan)
    return out


class Imitator:
    """Windows of all watched robots, and the recognition of their rewarded stretches."""

    def __init__(self, config: ImitationConfig, robot_id: str, body: Body, threshold_reward: float,
                 observe: Callable[[Perception], np.ndarray],
                 percept: Callable[[Perception], Percept],
                 choose: Chooser | None = None) -> None:
        self.config = config
        self.robot_id = robot_id
        self.body = body
        self.threshold_reward = threshold_reward
        self.observe = observe
        """Upsilon_s, the robot's own preprocessing of raw perception into I_s (Eq. 8.8)."""
        self.percept = percept
        """The skill layer's factored perception I_a, for the votes."""
        self.choose = choose or (lambda ids: ids)
        self.windows: dict[str, Window] = {}
        self.own = Range(config.change_rate)
        self.counters = Counters()
        self.log: deque[dict] = deque(maxlen=LOG_SIZE)
        """The last recognitions: demonstrator, time span, timeline, traces, what was imported."""

    def step(self, p: Perception, own_led: float, view: Callable[[], StrategyView],
             goals: Sequence[Goal]) -> list[ImportedEpisode]:
        """One tick: update the windows; recognise and return the episodes worth importing.

        `view` gives the strategy's current `StrategyView` (built only when needed)."""
        self.own.update(own_led, p.t)
        seen = {r.id: r for r in p.robots}
        ready: dict[str, list[Frame]] = {}
        for rid, d in seen.items():
            w = self.windows.get(rid)
            if w is None:
                # D's view is derived when a recognition first reads a frame (`understand`), not
                # as it arrives: most frames are never read (measured: the transforms were 17 %
                # of a six-robot learning + imitating run in one process)
                w = self.windows[rid] = Window(self.config)
            frames = w.add(p, d)
            if frames is not None:
                ready[rid] = frames
        for rid, w in self.windows.items():
            if rid not in seen:
                w.unseen()
        if not ready or not goals:
            return []
        chosen = set(self.choose(sorted(ready)))
        out: list[ImportedEpisode] = []
        snapshot: StrategyView | None = None
        for rid in sorted(ready):
            if rid not in chosen:
                continue
            self.counters.attempts += 1
            snapshot = snapshot or view()
            out.extend(self.understand(rid, ready[rid], snapshot, goals))
        return out

    def demonstrator_view(self, p: Perception, d: SeenRobot) -> Perception:
        """I^D of Eq. 8.7, with what D holds (the imitator itself appears in it with LED 0: no
        Upsilon of ours reads the LED).

        `imitator.held = "gripper"` (default): D holds an object when the world shows its jaws
        closed on one (`SeenRobot.gripper`, as §9's validity checks read it), the object between
        its jaws; one the imitator cannot see (beyond its range) is put where D's jaws are, so
        D's state is "holding" whether or not the imitator sees the object. "geometry": an
        object between D's jaws, judged with the imitator's own body, is held, whatever the jaws
        do (`held_object`). Why: with "geometry" a demonstrator counted as holding before it
        closed its jaws, and as empty-handed when its object lay beyond the imitator's range, so
        a carry seen at the edge of the range became "approach black" from empty to empty with
        the base's 10,000 in 0.3-0.9 s (14 such imports in 5,000 s of ch8_three_bases seed 1,
        and Q values up to 65,000 in the regions they fed)."""
        b = self.body
        v = demonstrator_view(p, d, self.robot_id, sensor_range=b.sensor_range, fov_deg=b.fov_deg)
        held = held_object(v, b.front, b.depth, b.half_span)
        objects = v.objects
        if self.config.held == "gripper":
            if d.gripper != "holding":
                return v
            if held < 0:  # out of the imitator's sight: where D's jaws hold it
                held = UNSEEN_HELD
                objects = (*objects, SeenObject(held, "unseen", 0.0, 0.0, 0.0, 0.0,
                                                b.front + b.depth / 2, 0.0, 0.0, 0.0))
        elif held < 0:
            return v
        return Perception(v.tick, v.t, SelfState(0.0, 0.0, "holding", False, False, held),
                          objects, v.bases, v.robots, ())

    def _derive(self, p: Perception, d: SeenRobot) -> tuple[np.ndarray, Percept, tuple[int, int]]:
        """What recognition needs of a frame, computed once, when first read: O^D's entry
        (Upsilon_s of D's view, Eq. 8.8), D's I_a for the votes, and which objects are D's
        "object" (nearest free one) and "held" one."""
        v = self.demonstrator_view(p, d)
        return np.asarray(self.observe(v), dtype=float), self.percept(v), deictic_ids(v)

    def understand(self, rid: str, frames: Sequence[Frame], view: StrategyView,
                   goals: Sequence[Goal]) -> list[ImportedEpisode]:
        """Recognise one stretch of `rid` and turn its traces into episodes worth importing."""
        for f in frames:
            if f.derived is None:
                f.derived = self._derive(f.perception, f.demonstrator)
        derived = [f.derived for f in frames]
        obs = np.array([o for o, _, _ in derived], dtype=float)
        times = np.array([f.t for f in frames], dtype=float)
        progress = progress_matrix(goals, [pc for _, pc, _ in derived])
        step_votes = votes(progress, self.config.vote_tolerance)
        # a step in which "object" or "held" became another object is no progress of a skill bound
        # to it: when D delivers, the released object becomes its nearest one, 2 m -> 0.3 m in a
        # tick, and "approach object" would take the delivery's reward (measured in ctf3)
        ids = np.array([i for _, _, i in derived], dtype=np.int64).reshape(-1, 2)
        for col, name in ((0, "object"), (1, "held")):
            changed = np.flatnonzero(ids[1:, col] != ids[:-1, col]) + 1
            bound = [j for j, g in enumerate(goals) if name in g.skill.objects]
            if len(changed) and bound:
                step_votes[np.ix_(changed, bound)] = 0.0
        # a skill that does not apply in D's state explains none of its steps: while D holds an
        # object, "approach object" voted for approaching the next free one as D crept forward
        # closing its jaws or carried past it, and took the collection's 10 (or a base's reward)
        # as a holding -> holding self-loop (measured, ch8_three_bases seed 1: 359 such imports
        # in 5,000 s, which raised Q(approach object | holding) above Q(approach black | holding))
        free = [j for j, g in enumerate(goals) if g.free_gripper]
        if self.config.applicable_votes and free:
            held_before = np.flatnonzero(ids[:-1, 1] >= 0) + 1
            step_votes[np.ix_(held_before, free)] = 0.0
        traces = recognize(view, obs, times, step_votes, self.config.theta_obs, self.config.k,
                           self.config.min_trace_steps)
        if self.config.condense == "action":  # one interaction per skill run, as own ones
            traces = [merge_action_runs(tr) for tr in traces]
        if traces and 0 < self._tail(traces[-1][-1], progress, len(frames)) <= self.config.tail_steps:
            last = traces[-1][-1]
            p_end = observation_likelihood(view, obs[-1:], self.config.k)[0]
            traces[-1][-1] = replace(last, end=len(frames) - 1,
                                     next_region=int(view.regions[int(np.argmax(p_end))]))
        self.counters.traces += len(traces)
        leds = np.array([f.demonstrator.led for f in frames], dtype=float)
        d = self.windows[rid].led
        own_scale, d_scale = ((self.own.span, d.span) if self.config.calibration == "range"
                              else (self.own.drift, d.drift))
        if own_scale <= 0 or d_scale <= 0:  # one of them not measured yet: no rescaling
            own_scale = d_scale = 1.0
        mu_hat = approximate_motivation(leds, own_scale, d_scale)
        r, rho = tick_rewards(mu_hat, times, self.threshold_reward)
        out = []
        names = [g.label for g in goals]
        entry = {"demonstrator": rid, "t_start": float(times[0]), "t_end": float(times[-1]),
                 "timeline": [(float(times[a]), float(times[b]), names[k] if k >= 0 else None)
                              for a, b, k in timeline(step_votes, self.config.theta_obs, 2)],
                 "traces": [[(float(times[s.start]), float(times[s.end]), s.region, names[s.action],
                              s.next_region) for s in tr] for tr in traces],
                 "imported": 0}
        self.log.append(entry)
        for trace in traces:
            ep = episode(rid, trace, obs, times, r, rho)
            if ep.transition_reward >= self.config.min_reward:
                out.append(ep)
                entry["imported"] += len(ep.actions)
                self.counters.imported_episodes += 1
                self.counters.imported_interactions += len(ep.actions)
                self.counters.per_demonstrator[rid] = (self.counters.per_demonstrator.get(rid, 0)
                                                       + len(ep.actions))
            else:
                self.counters.rejected += 1
        return out

    def _tail(self, last, progress: np.ndarray, n: int) -> int:
        """Not-understood steps after the last recognised interaction `last` that count against
        `tail_steps`: all of them, or (`tail_at_goal`) all but those in which its skill is at
        its optimum (Eq. 8.18's tolerance), D waiting for the outcome of what it did. 0 when
        the interaction reaches the end of the stretch."""
        tail = n - 1 - last.end
        if tail <= 0 or not self.config.tail_at_goal:
            return tail
        at_goal = progress[last.end + 1:, last.action] >= 1.0 - self.config.vote_tolerance
        return max(1, tail - int(np.count_nonzero(at_goal)))

    def to_dict(self) -> dict:
        """Plain data for the knowledge checkpoint: counters and the recognition log."""
        c = self.counters
        return {"counters": {"attempts": c.attempts, "traces": c.traces,
                             "imported_episodes": c.imported_episodes,
                             "imported_interactions": c.imported_interactions, "rejected": c.rejected,
                             "per_demonstrator": dict(c.per_demonstrator)},
                "log": list(self.log)}

    def restore(self, data: dict) -> None:
        """Continue from `to_dict()`: the counters and the recognition log (the windows of the
        robots being watched start afresh)."""
        c = dict(data["counters"])
        c["per_demonstrator"] = {str(k): int(v) for k, v in c.get("per_demonstrator", {}).items()}
        self.counters = Counters(**c)
        self.log = deque(data.get("log", []), maxlen=LOG_SIZE)

    def status(self) -> dict[str, float]:
        c = self.counters
        return {"imitation_attempts": float(c.attempts), "imitation_traces": float(c.traces),
                "imitation_episodes": float(c.imported_episodes),
                "imitation_interactions": float(c.imported_interactions),
                "imitation_rejected": float(c.rejected), "watched": float(len(self.windows))}
