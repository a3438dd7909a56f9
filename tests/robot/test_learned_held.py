"""A learned approach whose object is now in the jaws (`skill.held`, swarm/robot/learned.py)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from swarm.config import RobotConfig
from swarm.protocol import Perception, SeenBase, SeenObject, SelfState
from swarm.robot.learned import LearnedAction, LearnedSkills
from swarm.robot.preprocess import factored_perception
from swarm.robot.skills import FAILURE, RUNNING, SUCCESS
from swarm.skill.functions import BoundSkill, ErrorFunction, Skill

APPROACH = BoundSkill(Skill((ErrorFunction("distance", "decrease"), ErrorFunction("angle", "decrease"))),
                      ("object", "object"))


def _perception(t: float, x: float, holding: bool) -> Perception:
    ball = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, x, 0.0, 0.09, 0.0)
    me = SelfState(0.0, 0.0, "holding" if holding else "open", False, False, 7 if holding else -1)
    return Perception(int(10 * t), t, me, objects=(ball,))


def _skills(held: str) -> LearnedSkills:
    base = RobotConfig(id="r1")
    robot = replace(base, skill=replace(base.skill, held=held, success="each", step_seconds=0.1))
    skills = LearnedSkills(robot)
    for d, a in ((0.275, -3.0), (5.7, 3.0)):  # the ranges exploration saw
        skills.layer.extremes.update({("object", "distance"): d, ("object", "angle"): a})
    skills.layer.actions.append(APPROACH)
    return skills


def _run(skills: LearnedSkills, action: LearnedAction, ticks: list[tuple[float, float, bool]]) -> list[str]:
    out = []
    for t, x, holding in ticks:
        p = _perception(t, x, holding)
        skills.percept = factored_perception(p, skills.robot.skill.features)
        if not out:
            action.start(p)
        out.append(action.step(p).status)
    return out


@pytest.mark.parametrize("held, last", [("extreme", SUCCESS), ("lost", FAILURE)])
def test_a_grasp_ends_the_approach_in_success_only_when_the_held_object_counts_at_its_optimum(held, last):
    """The object creeps from 1.0 m to the jaws and is seized at 0.2 s. A held object is no
    "nearest free object": with "lost" the approach's features vanish and it fails after
    lost_seconds (1 s), its own grasp reported as a failure; with "extreme" the held object is
    at the optimum of its features and the grasp is the success."""
    skills = _skills(held)
    ticks = [(0.0, 1.0, False), (0.1, 0.5, False)] + [(0.2 + 0.1 * k, 0.31, True) for k in range(13)]
    statuses = _run(skills, LearnedAction(skills, 0), ticks)
    assert statuses[:2] == [RUNNING, RUNNING]
    assert statuses[-1] == last
    if held == "extreme":
        assert statuses[2] == SUCCESS, "the first tick holding it"


def test_an_approach_started_while_holding_does_not_count_the_held_object():
    """Started with the object already in the jaws it is the earlier case ("not applicable" for
    the hand-made skill): no instant success from the held object."""
    skills = _skills("extreme")
    statuses = _run(skills, LearnedAction(skills, 0), [(0.1 * k, 0.31, True) for k in range(5)])
    assert SUCCESS not in statuses


def test_an_action_bound_to_the_held_object_is_not_perceived_one_bound_to_a_base_is():
    """`skill.unperceived = "unavailable"` offers only the actions whose bound features are in
    I_a: holding, the object leaves I_a, so the approach is masked and the base's stays."""
    skills = _skills("extreme")
    to_base = BoundSkill(Skill((ErrorFunction("distance", "decrease"),)), ("red",))
    skills.layer.actions.append(to_base)
    base = SeenBase("red", 2.0, 0.5, 0.35)
    for holding, expected in ((False, [True, True]), (True, [False, True])):
        p = replace(_perception(1.0, 0.31, holding), bases=(base,))
        skills.percept = factored_perception(p, skills.robot.skill.features)
        assert skills.perceived().tolist() == expected
