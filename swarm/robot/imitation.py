"""Wiring of the imitation layer (§8) into a learning robot: its body, preprocessing and goals.

The imitator judges what it sees with its own means (§8.3, §8.4.2): its own preprocessing
Upsilon_s (the strategy's observation), its own skill-layer perception I_a, its own gripper
geometry for where another robot holds an object (what it holds is read from the jaws the world
shows, `imitator.held`), and its own actions as goals with progress thresholds:
- learned skills: their bound skill and the C_s, C_a the skill layer calibrated (Eq. 6.5);
- hand-made skills (§8.6.1 "predefined skills ... provided by the skill layer"): "approach the
  nearest object" is decrease distance(object), successful when the object is between the jaws
  (C_s = chassis front + jaw depth), and applies only with an empty gripper as the skill does
  (it explains no step the demonstrator starts holding an object); "approach base b" is
  decrease distance(b), successful on the base (C_s = its radius); both abort beyond the
  sensor range (C_a). Our reading of §8.6.1. "lift the held object" is increase height(held),
  done at 90 % of the robot's lift.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from swarm.config import LIFT_HEIGHT, RobotConfig, Scenario
from swarm.imitation.imitator import Body, Goal, Imitator
from swarm.protocol import Perception
from swarm.robot.preprocess import factored_perception
from swarm.robot.skills import ApproachBase, ApproachObject, LiftObject
from swarm.skill.functions import BoundSkill, ErrorFunction, Skill

_APPROACH = Skill((ErrorFunction("distance", "decrease"),))
_LIFT = Skill((ErrorFunction("height", "increase"),))


def body_of(robot: RobotConfig) -> Body:
    m = robot.morphology
    return Body(front=m.chassis[0] / 2, depth=m.gripper_length, half_span=m.gripper_span / 2,
                sensor_range=robot.sensor.range, fov_deg=robot.sensor.fov)


def make_imitator(scenario: Scenario, robot: RobotConfig,
                  observe: Callable[[Perception], np.ndarray]) -> Imitator:
    """The imitator of `robot`, seeing through `observe` (its Upsilon_s)."""
    features = robot.skill.features
    return Imitator(robot.imitator, robot.id, body_of(robot), scenario.motivation.threshold_reward,
                    observe, lambda p: factored_perception(p, features))


def manual_goals(skills: Sequence, robot: RobotConfig, base_radius: dict[str, float],
                 rest_height: float) -> list[Goal]:
    """The hand-made skills as goals (module docstring); `rest_height` is the height of an
    object's centre resting on the floor (the lowest of the scenario's objects)."""
    b, reach = body_of(robot), robot.sensor.range
    out = []
    for s in skills:
        if isinstance(s, ApproachObject):
            out.append(Goal(BoundSkill(_APPROACH, ("object",)), b.front + b.depth, reach, s.name,
                            free_gripper=True))
        elif isinstance(s, ApproachBase):
            out.append(Goal(BoundSkill(_APPROACH, (s.base_id,)), base_radius[s.base_id], reach, s.name))
        elif isinstance(s, LiftObject):
            # increase height(held) (Eq. 6.2: error 1/|z|): done at 90 % of the lift, failed on the floor
            out.append(Goal(BoundSkill(_LIFT, ("held",)), 1.0 / (rest_height + 0.9 * LIFT_HEIGHT),
                            1.0 / rest_height, s.name))
        else:
            raise TypeError(f"no goal for skill {s!r}")
    return out
