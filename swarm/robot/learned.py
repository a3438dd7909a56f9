"""The skill layer (§6) as the learning controller's action set (`skills = "learned"`).

`LearnedSkills` feeds the skill layer the factored perception I_a of Eq. 7.6 (angle and
distance of the nearest object and of every base) each tick, runs its exploration mode while
the strategy waits, and wraps every notified action (a skill bound to objects, Eq. 6.7) in the
same start/step interface as the hand-made skills, so the strategy treats both alike.

The skill layer controls the two degrees of freedom of §7.3 (forward speed and turn rate). The
gripper is not one of them: the thesis' Pioneer pushes with a passive gripper, ours has jaws
that must close to hold, so a fixed reflex closes them while a free object sits between the
jaws and keeps them closed while holding (our choice; it is morphology, not a learned skill, and
it is the same test the hand-made approach skill uses).

Which actions the strategy may start (`applicable`): with `skill.unperceived` other than "fail"
not those whose bound features are missing from I_a, and with `skill.satisfied = "unavailable"`
not those whose goal holds already (ours: as a hand-made skill fails where it does not apply;
the thesis offers every action everywhere and lets the strategy learn where each is useless).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from swarm.config import RobotConfig
from swarm.imitation.imitator import Goal
from swarm.protocol import Perception
from swarm.robot.preprocess import factored_perception
from swarm.robot.skills import RUNNING, SkillStep
from swarm.skill.functions import SkillError, thresholds
from swarm.skill.layer import EXPLORATION, SkillLayer


class GripReflex:
    """Close the jaws while a free object sits between them; hold what is held."""

    def __init__(self, robot: RobotConfig) -> None:
        m = robot.morphology
        self.front = m.chassis[0] / 2
        self.depth = m.gripper_length
        self.half_span = m.gripper_span / 2

    def __call__(self, p: Perception) -> bool:
        if p.self_state.gripper == "holding":
            return True
        return any(self.front <= o.x <= self.front + self.depth and abs(o.y) < self.half_span
                   for o in p.objects)


class LearnedAction:
    """One notified action of the skill layer, with the hand-made skills' start/step interface."""

    def __init__(self, owner: LearnedSkills, index: int) -> None:
        self.owner = owner
        self.index = index
        self.name = owner.layer.actions[index].name
        self._empty_at_start = False

    def start(self, p: Perception) -> None:
        self._empty_at_start = p.self_state.gripper != "holding"
        self.owner.layer.start(self.index, self.owner.percept, p.t)

    def step(self, p: Perception) -> SkillStep:
        percept = self.owner.percept
        if (self.owner.robot.skill.held == "extreme" and self._empty_at_start
                and p.self_state.gripper == "holding"):
            percept = self.owner.held_percept(self.index)
        motor, status = self.owner.layer.execute(percept, p.t)
        return SkillStep((float(motor[0]), float(motor[1])), self.owner.grip(p), status)


class LearnedSkills:
    """The skill layer wired to perceptions and commands of one robot."""

    def __init__(self, robot: RobotConfig) -> None:
        self.robot = robot
        self.layer = SkillLayer(robot.skill, n_actuators=2)
        self.grip = GripReflex(robot)
        self.percept: dict[tuple[str, str], float] = {}
        self._wrapped = 0

    @property
    def exploring(self) -> bool:
        return self.layer.mode == EXPLORATION

    def perceive(self, p: Perception) -> None:
        """Every tick, in both modes: models, ranking and extremes learn (§6.1.2)."""
        self.percept = factored_perception(p, self.robot.skill.features)
        own = {f"self.{k}": float(getattr(p.self_state, k)) for k in self.robot.skill.own_motion}
        self.layer.perceive(self.percept, p.t, own)

    def held_percept(self, index: int) -> dict[tuple[str, str], float]:
        """I_a with the objects action `index` is bound to at the optimum of their features, as
        an object in the jaws is (`skill.held = "extreme"`): the value of smallest |v| in the
        range seen, the range's near end or 0 (the goal of "decrease", Eq. 7.5, the one control
        function of §7.3; an "increase" or "keep" action bound to the object would see its held
        object there too, which is not its optimum: the option is meant for §7.3's skills)."""
        action = self.layer.actions[index]
        out = dict(self.percept)
        for obj in dict.fromkeys(action.objects):
            for feature in self.layer.extremes.features_of(obj):
                lo, hi = self.layer.extremes.range(feature, obj)
                out[(obj, feature)] = 0.0 if lo <= 0.0 <= hi else (lo if lo > 0.0 else hi)
        return out

    def perceived(self) -> np.ndarray:
        """Per notified action: whether every feature it is bound to is in I_a now (an action
        bound to the held object, or to one out of view, is not; `skill.unperceived`)."""
        return np.array([all((obj, e.feature) in self.percept for e, obj in zip(a.skill.errors, a.objects))
                         for a in self.layer.actions], dtype=bool)

    def applicable(self) -> np.ndarray:
        """Per notified action: whether it may start now, by `skill.unperceived` (its bound
        features in I_a) and `skill.satisfied` (its goal not holding already)."""
        ok = np.ones(len(self.layer.actions), dtype=bool)
        if self.robot.skill.unperceived != "fail":
            ok &= self.perceived()
        if self.robot.skill.satisfied == "unavailable":
            ok &= ~self.layer.satisfied(self.percept)
        return ok

    def explore(self, p: Perception, rng: np.random.Generator) -> SkillStep:
        """One exploration tick (§6.1.1)."""
        motor = self.layer.explore(self.percept, p.t, rng)
        return SkillStep((float(motor[0]), float(motor[1])), self.grip(p), RUNNING)

    def new_actions(self) -> list[LearnedAction]:
        """Actions notified since the last call, wrapped (§6.2.1.3)."""
        self.layer.pop_new_actions()
        new = [LearnedAction(self, i) for i in range(self._wrapped, len(self.layer.actions))]
        self._wrapped = len(self.layer.actions)
        return new

    def actions(self) -> list[LearnedAction]:
        """All notified actions, wrapped (after a restore)."""
        self._wrapped = len(self.layer.actions)
        return [LearnedAction(self, i) for i in range(self._wrapped)]

    def goals(self) -> list[Goal]:
        """Every notified action with the thresholds it runs with (Eq. 6.5), for imitation's votes;
        an action whose thresholds cannot be calibrated yet gets nan ones (it never votes)."""
        out = []
        for a in self.layer.actions:
            try:
                c_s, c_a = thresholds(a, self.layer.extremes, self.robot.skill.tolerance,
                                      self.layer.relative)
            except SkillError:
                c_s = c_a = float("nan")
            out.append(Goal(a, c_s, c_a, a.name))
        return out

    def done_exploring(self, t: float) -> bool:
        """§5.7: the strategy takes over when nothing is left to train or exploration took too long."""
        return bool(self.layer.actions) and (
            self.layer.exhausted() or self.layer.explored_for(t) > self.robot.skill.exploration_limit)

    def exploit(self) -> None:
        self.layer.exploit()

    def status(self) -> dict[str, Any]:
        return self.layer.status()

    def to_dict(self) -> dict[str, Any]:
        return self.layer.to_dict()

    def restore(self, data: dict[str, Any]) -> None:
        self.layer = SkillLayer.from_dict(data, n_actuators=2)
        self._wrapped = 0
