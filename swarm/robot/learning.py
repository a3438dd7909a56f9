"""`controller = "learning"`: the motivation and strategy layers over the manual skills (§7.4).

The thesis' "manual" condition: the motivation layer (§4) rewards, the strategy layer (§5)
learns which skill to run in which region, and the skills are hand-made (`swarm.robot.skills`,
§8.6.1: approach the nearest object, approach each base). One strategy per drive (§5: "one
strategy for each motivation"); the active drive (largest mu^p, Eq. 4.5) chooses.

An SMDP action lasts until its skill ends (success or failure) or its time limit; then one
interaction (o, a, d, (r, rho), f) is recorded (Eq. 5.1): d the simulated time it took, r the
sum of the transition rewards and rho the mean reward rate over it (both split per Eq. 5.11 by
the motivation layer on every tick), f = the skill failed. The next action is chosen at once
from the new observation. Choice where the thesis is silent: a skill is not interrupted by
the sample-frequency triggers of §5.6, because the skills end by themselves (success, abort or
time limit) and their end is the natural sample point.

A hand-made "approach base X" needs X in the perception (seen now, or remembered with
`sensor.memory`); before the robot has ever perceived X it can only circle looking and give up
("blind"). Choice where the thesis is silent (`unseen_target = "unavailable"`, ours): such an
approach is not offered to the strategy (`Strategy.act`'s `available`) while another base is
known. Traced in a replay of `ch8_three_bases`, alone, seed 1: a robot's holding regions kept
the one "approach black" that had failed blind before it ever saw black (f = 1, n = 1), valued
below the cheap bases long after black was remembered, until P_f happened to explore it;
dropping the blind interactions instead left the action untried, and the "elsewhere" prior
(`strategy.untried_q`) then made it greedy: one robot circled blind 114 times in 3,000 s.
`unseen_target = "record"` keeps every skill available and every blind failure (§5 as printed).

With `skills = "learned"` the action set is the skill layer's (§6, `swarm.robot.learned`): the
robot starts in exploration mode, where the skill layer babbles and the strategy waits (§6.1);
each skill it notifies becomes one more action (`Strategy.add_actions`); the strategy takes
control (§5.7) when the skill layer has nothing left to train, or after
`skill.exploration_limit` seconds once at least one skill is reliable.

With `affordance.explore_seconds` > 0 the robot first runs the affordance exploration behaviours
(`swarm.robot.explorer`) for that long, as the robots of §9.7 explore the objects before anything
else; its affordance observer (when it chooses by affordances) records its own tests and what it
sees of the others' from the start. The strategy and the imitator wait meanwhile: nothing of the
task is done, so there is nothing to learn or imitate (our choice; the thesis runs exploration and
the task as separate experiments).

The controller runs through its phases in this order, each until it is done (`phase`):
"affordances" (the exploration behaviours, while `affordance.explore_seconds` last), "skills"
(the skill layer's babbling, with `skills = "learned"`, until it hands control to the strategy)
and "task" (strategy, imitation and skills); a phase that does not apply is skipped. Every
component is built in the constructor.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from swarm.affordance.chooser import AffordanceChooser, RandomChooser
from swarm.affordance.observer import AffordanceObserver
from swarm.affordance.table import AffordanceTable
from swarm.config import RobotConfig, Scenario
from swarm.imitation.imitator import Goal
from swarm.imitation.recognize import view_of
from swarm.motivation import MotivationState
from swarm.protocol import Command, Perception
from swarm.robot.explorer import ExplorerController
from swarm.robot.imitation import make_imitator, manual_goals
from swarm.robot.preprocess import collect_observation, push_observation
from swarm.robot.skills import RUNNING, manual_skills
from swarm.strategy import Strategy

if TYPE_CHECKING:
    from swarm.robot.learned import LearnedSkills

PHASES = ("affordances", "skills", "task")
"""A learning robot's phases, in order (see the module docstring)."""


class LearningController:
    """Motivation → strategy → skills (hand-made, or learned by the skill layer)."""

    name = "learning"

    def __init__(self, scenario: Scenario, robot: RobotConfig, rng: np.random.Generator,
                 passive: bool = False):
        self.rng = rng
        self.passive = passive
        """An observer: it never acts, it only watches and imitates (§8.4.3's fixed roles)."""
        self.robot = robot
        self.base_ids = [b.id for b in scenario.world.bases]
        self.sensor_range = robot.sensor.range
        mot = scenario.motivation
        self.drive = mot.drive
        self.goal_base = mot.goal_base or (self.base_ids[0] if self.base_ids else "")
        self.obs_dim = 4 if self.drive == "push" else 3
        self.learned: LearnedSkills | None = None
        if robot.skills == "learned":
            # imported here: the skill layer's regressions (scikit-learn, scipy) cost a robot
            # with hand-made skills 1.3 s of start-up
            from swarm.robot.learned import LearnedSkills
            self.learned = LearnedSkills(robot)
        self.skills = [] if self.learned else manual_skills(robot, self.base_ids)
        # one drive per robot in the shipped scenarios: one strategy; with learned skills it has
        # no actions until the skill layer announces its first skills (§6.1.1)
        self.strategies = [Strategy(self.obs_dim, len(self.skills), robot.strategy)]
        self._action: int | None = None
        self._r = 0.0
        self._rho_integral = 0.0
        self._t0 = 0.0
        self._last_t: float | None = None
        self._state = "start"
        self._ended = None
        self._seen_bases: set[str] = set()
        """Every base this robot has perceived (for `unseen_target`; not kept in checkpoints, as
        the base memory is not: a restarted robot looks again)."""
        self.on_interaction: Callable[[dict], None] | None = None
        """Called after each recorded interaction with what the strategy saw and chose (for
        `swarm debug`; None in a normal run)."""
        # one fixed child stream per component (Generator.spawn draws nothing from `rng`), so
        # that turning the random chooser or an exploration phase on does not shift the
        # strategy's stream
        chooser_rng, explorer_rng = rng.spawn(2)
        self.imitator = make_imitator(scenario, robot, self.observation) if robot.imitation else None
        self.affordances: AffordanceObserver | None = None
        self.chooser: AffordanceChooser | RandomChooser | None = None
        if self.imitator is not None and robot.demonstrator == "affordance":
            self.affordances = AffordanceObserver(robot.id)
            c = robot.affordance
            threshold = float("inf") if c.threshold is None else c.threshold
            self.chooser = AffordanceChooser(self.affordances, c.eta, threshold, c.clustered, c.min_objects,
                                             c.objects)
        elif self.imitator is not None and robot.demonstrator == "random":
            self.chooser = RandomChooser(robot.id, chooser_rng)
        if self.chooser is not None:
            self.imitator.choose = self.chooser
        self.explore_until = robot.affordance.explore_seconds
        self.explorer: ExplorerController | None = None
        if self.explore_until > 0 and not passive:
            self.explorer = ExplorerController(scenario, robot, explorer_rng, rounds=robot.explore_rounds,
                                               observer=self.affordances)
        self.phase = PHASES[0]
        self._next_phase()
        self.period = scenario.world.control_period
        self._base_radius = {b.id: b.radius for b in scenario.world.bases}
        self._rest_height = min((o.width if o.shape == "sphere" else o.height) / 2
                                for o in scenario.world.objects) if scenario.world.objects else 0.1

    def observation(self, p: Perception) -> np.ndarray:
        """I_s of the robot's drive (Eq. 7.3 or §8.6)."""
        if self.drive == "push":
            return push_observation(p, self.goal_base, self.sensor_range,
                                    self.robot.held_observation == "zero")
        return collect_observation(p, self.base_ids, self.sensor_range)

    def state(self) -> str:
        return self._state

    def status_extra(self) -> dict[str, float]:
        out = {**self.strategies[0].status(), "action": float(-1 if self._action is None else self._action)}
        if self.learned:
            out.update(self.learned.status())
        if self.imitator:
            out.update(self.imitator.status())
        if self.affordances is not None:
            out.update(self.affordances.status())
            out.update(self.chooser.status())
        return out

    def goals(self) -> list[Goal]:
        """Each action as a goal on I_a with its progress thresholds, for the votes of §8.4.2."""
        if self.learned is not None:
            return self.learned.goals()
        return manual_goals(self.skills, self.robot, self._base_radius, self._rest_height)

    def _imitate(self, p: Perception, motivation: MotivationState, strategy: Strategy) -> None:
        """§8: watch the others; import what is understood and rewarding as separate episodes."""
        for ep in self.imitator.step(p, motivation.wellbeing, lambda: view_of(strategy), self.goals()):
            strategy.import_episode(ep.observations, ep.actions, ep.durations, ep.reward_splits,
                                    source=f"imitation:{ep.demonstrator}", rng=self.rng)

    def _applies(self, phase: str) -> bool:
        if phase == "affordances":
            return self.explorer is not None
        if phase == "skills":
            return self.learned is not None and self.learned.exploring
        return True

    def _next_phase(self) -> None:
        """From the current phase to the first one at or after it that applies."""
        i = PHASES.index(self.phase)
        while not self._applies(PHASES[i]):
            i += 1
        self.phase = PHASES[i]

    def step(self, p: Perception, motivation: MotivationState) -> Command:
        if self.phase == "affordances":
            if p.t < self.explore_until:
                self._state = f"affordances:{self.explorer.state()}"
                # its task is still ahead: never `done` for the world's --until-explored rule
                return replace(self.explorer.step(p), done=False)
            self.explorer = None  # the task begins; the next skill opens the gripper as it needs
            self.phase = "skills"
            self._next_phase()
        if self.learned is not None:
            self.learned.perceive(p)
        self._seen_bases.update(b.id for b in p.bases)
        if self.phase == "skills":
            if self.learned.exploring:
                return self._explore(p)
            self.phase = "task"
        strategy = self.strategies[motivation.active if motivation.active < len(self.strategies)
                                   else 0]
        if self.affordances is not None:
            self.affordances.step(p)
        if self.imitator is not None:
            self._imitate(p, motivation, strategy)
        if self.passive:
            self._state = "watching"
            return Command(tick=p.tick)
        dt = 0.0 if self._last_t is None else p.t - self._last_t
        self._last_t = p.t
        a = motivation.active
        if self._action is None:
            strategy.observe(self.observation(p))
            self._start(self._choose(strategy, p), p)
        else:
            self._r += motivation.r[a]
            self._rho_integral += motivation.rho[a] * dt
        if self._ended is not None:  # the skill started last tick ended at once
            result, self._ended = self._ended, None
        else:
            result = self.skills[self._action].step(p)
        if result.status != RUNNING and not self._sample_due(p):
            # §5.6: the skill ended but nothing changed yet (no move beyond theta_o, no
            # transition reward beyond theta_r, theta_t not passed): no new sample, the robot
            # waits with the skill's last grip
            self._ended = result
            self._state = f"{self.skills[self._action].name}:done"
            return Command(tick=p.tick, motor=(0.0, 0.0), grip=result.grip, lift=result.lift)
        if result.status != RUNNING:
            o = self.observation(p)
            d = p.t - self._t0
            rho = self._rho_integral / d if d > 0 else 0.0
            done, o0, r = self._action, self._o0, self._r
            s0 = strategy.region(o0)
            s1 = strategy.observe(o, (r, rho), d, result.status == "failure", action=done,
                                  rng=self.rng)
            self._start(self._choose(strategy, p), p)
            if self.on_interaction is not None:
                self.on_interaction({
                    "t": p.t, "o": o0.tolist(), "s": s0, "a": done, "d": d, "r": r, "rho": rho,
                    "failed": result.status == "failure", "o2": o.tolist(), "s2": s1,
                    "next": self._action, "holding": p.self_state.holding >= 0,
                    "why": getattr(result, "why", ""),
                    "robot_near": min((math.hypot(q.x, q.y) for q in p.robots), default=None),
                    "change": strategy.last_change, "strategy": strategy})
            result = self.skills[self._action].step(p)
            if result.status != RUNNING:
                # it ends on its first tick: recorded at the next one (d = one period), not
                # stepped again, where its start would be forgotten
                self._ended = result
        return Command(tick=p.tick, motor=result.motor, grip=result.grip, lift=result.lift)

    def _explore(self, p: Perception) -> Command:
        """§6.1.1: the skill layer babbles and trains; the strategy waits and collects actions."""
        learned = self.learned
        result = learned.explore(p, self.rng)
        new = learned.new_actions()
        if new:
            self.skills.extend(new)
            self.strategies[0].add_actions(len(new))
        if self.skills and learned.done_exploring(p.t):
            learned.exploit()
        self._state = "explore"
        self._last_t = p.t
        return Command(tick=p.tick, motor=result.motor, grip=result.grip, lift=False)

    def knowledge(self) -> dict:
        """Everything learned, as plain data (for the robot's checkpoint)."""
        out = {"strategies": [s.to_dict() for s in self.strategies]}
        if self.learned is not None:
            out["skill_layer"] = self.learned.to_dict()
        if self.imitator is not None:
            out["imitation"] = self.imitator.to_dict()
        if self.affordances is not None:
            out["affordances"] = self.affordances.table.to_dict()
            out["demonstrator"] = {"imitatee": self.chooser.imitatee, "distances": self.chooser.distances}
        return out

    def restore(self, data: dict) -> None:
        """Continue from `knowledge()`; the skill in progress is not restored (a new one starts)."""
        self.strategies = [Strategy.from_dict(d) for d in data["strategies"]]
        if self.learned is not None and "skill_layer" in data:
            self.learned.restore(data["skill_layer"])
            self.skills = self.learned.actions()
        if not self.strategies:  # saved while exploring by code that made the strategy later
            self.strategies = [Strategy(self.obs_dim, len(self.skills), self.robot.strategy)]
        if self.imitator is not None and "imitation" in data:
            self.imitator.restore(data["imitation"])
        if self.affordances is not None and "affordances" in data:
            self.affordances.table = AffordanceTable.from_dict(data["affordances"])
        if self.affordances is not None and "demonstrator" in data:
            self.chooser.imitatee = data["demonstrator"]["imitatee"]
            self.chooser.distances = {str(k): float(v)
                                      for k, v in data["demonstrator"]["distances"].items()}
        self._action = None
        self._ended = None
        self._last_t = None

    def _choose(self, strategy: Strategy, p: Perception) -> int:
        """The next action at p among the available ones; with `skill.unperceived = "signal"`
        (or "evidence": as a masked row, by `skill.evidence_of` only where its features are not
        perceived, or the best unperceived action whether greedy or not) a greedy action that
        cannot start is first recorded as tried and failed in one control period
        (`SkillConfig.unperceived`)."""
        o = self.observation(p)
        available = self._available()
        mode = self.robot.skill.unperceived
        if available is not None and mode in ("signal", "evidence"):
            of = self.robot.skill.evidence_of
            # hand-made skills have no bound features: none counts as unperceived
            perceived = (self.learned.perceived() if self.learned is not None
                         else np.ones(len(self.skills), dtype=bool))
            if mode == "evidence" and of == "best":
                unseen = ~perceived
                q = strategy.q_values(o)
                tried = int(np.flatnonzero(unseen)[np.argmax(q[unseen])]) if unseen.any() else None
            else:
                greedy = strategy.greedy_action(o)
                tried = greedy if not available[greedy] and (
                    mode == "signal" or of == "masked" or not perceived[greedy]) else None
            if tried is not None:
                strategy.observe(o, (0.0, 0.0), self.period, True, action=tried, rng=self.rng,
                                 masked=mode == "evidence")
        return strategy.act(o, self.rng, available)

    def _available(self) -> np.ndarray | None:
        """The skills the strategy may choose now (`unseen_target`, config.py): None = all; with
        "unavailable" not the approaches to bases never perceived, unless no base is known at
        all (then a blind approach is the only search for one). Learned skills: with
        `skill.unperceived` other than "fail" not the actions whose bound features are not
        perceived now, and with `skill.satisfied = "unavailable"` not those whose goal holds
        already, unless none is left (then every action, as before)."""
        if self.learned is not None:
            if self.robot.skill.unperceived == "fail" and self.robot.skill.satisfied == "hold":
                return None
            ok = self.learned.applicable()
            return None if len(ok) != len(self.skills) or ok.all() or not ok.any() else ok
        if self.robot.unseen_target != "unavailable":
            return None
        bases = [getattr(k, "base_id", None) for k in self.skills]
        known = [b is None or b in self._seen_bases for b in bases]
        if all(known) or not any(b is not None and b in self._seen_bases for b in bases):
            return None
        return np.array(known)

    def _sample_due(self, p: Perception) -> bool:
        """A §5.6 trigger since the action started: the observation moved more than theta_o
        (scaled as the regions are), the transition reward exceeds theta_r, or theta_t seconds
        passed. Choices: the motivation trigger is on the transition reward r of Eq. 5.11 (a
        drive's excitation changes mu on every tick and would trigger after two); the check is
        made when a skill ends, not while it runs (skills end by themselves). Off with
        `strategy.sample_triggers = false` (every skill end is a sample, the earlier reading)."""
        c = self.robot.strategy
        if not c.sample_triggers:
            return True
        if p.t - self._t0 > c.theta_t or abs(self._r) > c.theta_r:
            return True
        moved = self.observation(p) - self._o0
        if c.observation_scale is not None:
            moved = moved / np.asarray(c.observation_scale, dtype=float)
        return float(np.linalg.norm(moved)) > c.theta_o

    def _start(self, action: int, p: Perception) -> None:
        self._action = int(action)
        self._r = 0.0
        self._rho_integral = 0.0
        self._t0 = p.t
        self._o0 = self.observation(p)
        self.skills[self._action].start(p)
        self._state = self.skills[self._action].name
