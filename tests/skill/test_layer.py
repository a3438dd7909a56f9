"""The skill layer on the pure differential-drive test bed: motor babbling learns to approach.

§6.1.1: in exploration mode the skill layer babbles, its models learn how angle and distance
respond to the motors, it trains the highest-ranked skills with the error minimizer and reports
those that succeed `reliable_after` times in a row. On the kinematic robot of
`swarm.skill.diffdrive` it must find "decrease angle" and "decrease distance" (§7.3's skills)
reliable, and then execute a notified action to success in exploitation mode.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from swarm.skill.config import SkillConfig
from swarm.skill.diffdrive import DiffDrive
from swarm.skill.layer import EXPLOITATION, FAILURE, RUNNING, SUCCESS, SkillLayer

CONFIG = SkillConfig(babble_seconds=40.0, skill_time_limit=20.0, max_attempts=25)


def babble(seed: int, seconds: float = 900.0, config: SkillConfig = CONFIG):
    rng = np.random.default_rng(seed)
    robot = DiffDrive()
    percept = robot.reset(rng)
    layer = SkillLayer(config)
    t, dt = 0.0, robot.params.dt
    while t < seconds and not layer.exhausted():
        layer.perceive(percept, t)
        motor = layer.explore(percept, t, rng)
        percept = robot.step(motor)
        t += dt
    return layer, robot, t


def test_motor_babbling_learns_to_decrease_angle_and_distance():
    layer, _, t = babble(seed=1)
    names = [s.name for s in layer.manager.reliable]
    print(f"after {t:.0f} s: reliable {names}; {layer.attempts} attempts, {layer.successes} successes;"
          f" given up {[s.name for s in layer.manager.given_up]}; actions {[a.name for a in layer.actions]}")
    assert "decrease angle" in names
    assert "decrease distance" in names
    assert layer.actions, "reliable skills become actions of the strategy (Eq. 6.7)"
    # Eq. 6.7: each reliable single-feature skill is bound to both objects of the test bed
    bound = {a.name for a in layer.actions}
    assert any("object" in n for n in bound) and any("yellow" in n for n in bound)


def run_action(layer: SkillLayer, robot: DiffDrive, name: str, trials: int, t: float,
               rng: np.random.Generator) -> tuple[int, float]:
    """Successes of the notified action `name` from `trials` random starts (exploitation)."""
    index = next(i for i, a in enumerate(layer.actions) if a.name == name)
    done = 0
    for _ in range(trials):
        percept = robot.reset(rng)
        layer.perceive(percept, t)
        layer.start(index, percept, t)
        outcome = RUNNING
        while outcome == RUNNING:
            motor, outcome = layer.execute(percept, t)
            percept = robot.step(motor)
            t += robot.params.dt
            layer.perceive(percept, t)
        done += outcome == SUCCESS
    return done, t


def test_notified_actions_reach_their_goal_in_exploitation_mode():
    """Example 6.3's approach (decrease angle and distance of the object) and turning towards
    it work from random starts. "decrease distance" alone is one-step greedy (Eq. 6.13): with
    the object to the side no command shortens the distance in one tick and the robot circles
    (the effect §7.4 discusses for Fig. 7.5); we measured it at 3-5 of 20, and only print it."""
    layer, robot, t = babble(seed=2)
    layer.exploit()
    assert layer.mode == EXPLOITATION
    rng = np.random.default_rng(5)
    results = {}
    for name in ("decrease angle(object) + decrease distance(object)", "decrease angle(object)",
                 "decrease distance(object)"):
        results[name], t = run_action(layer, robot, name, 10, t, rng)
    print(f"successes of 10 random starts: {results}")
    assert results["decrease angle(object) + decrease distance(object)"] >= 8
    assert results["decrease angle(object)"] >= 8


def test_babbling_is_reproducible():
    a, _, _ = babble(seed=3, seconds=120.0)
    b, _, _ = babble(seed=3, seconds=120.0)
    assert a.attempts == b.attempts and a.successes == b.successes
    assert [s.name for s in a.manager.reliable] == [s.name for s in b.manager.reliable]
    assert a.to_dict()["models"] == b.to_dict()["models"]


def test_checkpoint_round_trip_keeps_what_was_learned():
    layer, _, _ = babble(seed=4, seconds=200.0)
    again = SkillLayer.from_dict(layer.to_dict())
    assert [a.name for a in again.actions] == [a.name for a in layer.actions]
    assert [s.name for s in again.manager.reliable] == [s.name for s in layer.manager.reliable]
    assert again.status()["actions"] == layer.status()["actions"]


def test_a_skill_whose_object_is_not_perceived_fails():
    """Missing at the start: failure at once; lost while running: failure after lost_seconds
    (a held object leaves I_a; waiting out the time limit wasted 30 s each time on ctf1)."""
    layer = SkillLayer(SkillConfig(lost_seconds=1.0))
    skill = next(s for s in layer.manager.candidates if s.name == "decrease distance")
    layer.actions.append(layer.manager.bind(skill, ["object"])[0])
    layer.exploit()
    other = {("yellow", "angle"): 0.1, ("yellow", "distance"): 2.0}
    layer.start(0, other, 10.0)
    assert layer.execute(other, 10.0)[1] == FAILURE
    seen = {**other, ("object", "angle"): 0.2, ("object", "distance"): 1.5}
    layer.start(0, seen, 20.0)
    assert layer.execute(seen, 20.0)[1] == RUNNING
    assert layer.execute(other, 20.5)[1] == RUNNING  # a short gap is survived
    assert layer.execute(seen, 20.9)[1] == RUNNING
    assert layer.execute(other, 21.5)[1] == RUNNING
    assert layer.execute(other, 22.0)[1] == FAILURE  # unseen since 20.9


def test_a_run_that_stops_making_progress_fails_after_stall_seconds():
    """`stall_seconds` = 2: W must fall below its best by the tolerance's share of the range
    (0.02 x 4.7 m here) within 2 s; a run that keeps closing in stays running, one that hovers
    fails, and with None only the time limit would end it."""
    def layer_for(stall):
        layer = SkillLayer(SkillConfig(stall_seconds=stall, skill_time_limit=30.0))
        skill = next(s for s in layer.manager.candidates if s.name == "decrease distance")
        layer.actions.append(layer.manager.bind(skill, ["object"])[0])
        for d in (0.3, 5.0):
            layer.extremes.update({("object", "distance"): d})
        layer.exploit()
        return layer

    def seen(d):
        return {("object", "distance"): d}

    closing = layer_for(2.0)
    closing.start(0, seen(3.0), 0.0)
    assert all(closing.execute(seen(3.0 - 0.1 * k), 0.5 * k)[1] == RUNNING for k in range(1, 20))
    for stall, last in ((2.0, FAILURE), (None, RUNNING)):
        hover = layer_for(stall)
        hover.start(0, seen(3.0), 0.0)
        statuses = [hover.execute(seen(2.0 + 0.05 * (k % 2)), 0.5 * k)[1] for k in range(1, 10)]
        assert statuses[:5] == [RUNNING] * 5 and statuses[-1] == last


def test_run_time_limit_bounds_the_requested_runs_instead_of_the_skill_time_limit():
    """A requested run that keeps closing in fails at `skill_time_limit` (30 s), or with
    `run_time_limit` (60 s) runs on past it and fails after that."""
    def status_at(t, run_limit):
        layer = SkillLayer(SkillConfig(skill_time_limit=30.0, run_time_limit=run_limit))
        skill = next(s for s in layer.manager.candidates if s.name == "decrease distance")
        layer.actions.append(layer.manager.bind(skill, ["object"])[0])
        for d in (0.3, 9.0):
            layer.extremes.update({("object", "distance"): d})
        layer.exploit()
        layer.start(0, {("object", "distance"): 8.0}, 0.0)
        return layer.execute({("object", "distance"): 8.0 - 0.1 * t}, t)[1]

    assert status_at(29.0, None) == RUNNING and status_at(31.0, None) == FAILURE
    assert status_at(31.0, 60.0) == RUNNING and status_at(61.0, 60.0) == FAILURE


def test_satisfied_tells_the_actions_whose_goal_holds_already():
    """An action's goal holds when every error is at its success level (the nearest distance
    seen plus the tolerance's share); unperceived or uncalibrated actions are not satisfied."""
    layer = SkillLayer(SkillConfig())
    skill = next(s for s in layer.manager.candidates if s.name == "decrease distance")
    layer.actions += [layer.manager.bind(skill, ["object"])[0], layer.manager.bind(skill, ["red"])[0]]
    for d in (0.3, 5.0):
        layer.extremes.update({("object", "distance"): d})
    near, far = {("object", "distance"): 0.3}, {("object", "distance"): 3.0}
    assert layer.satisfied(near).tolist() == [True, False]  # "red": not perceived
    assert layer.satisfied(far).tolist() == [False, False]
    assert layer.satisfied({**near, ("red", "distance"): 0.0}).tolist() == [True, False]  # red uncalibrated


def test_a_step_longer_than_the_tick_holds_the_command_and_learns_once_per_step():
    """`step_seconds` = 3 ticks: the layer learns from one experience per step and commands a
    new motor vector only at a step's start, in exploration and in exploitation."""
    config = dataclasses.replace(CONFIG, step_seconds=0.3)
    rng = np.random.default_rng(6)
    robot = DiffDrive()
    percept = robot.reset(rng)
    layer = SkillLayer(config)
    seen = []
    observe = layer.models.observe
    layer.models.observe = lambda *a: (seen.append(1), observe(*a))[1]
    motors = []
    for k in range(600):
        t = k * robot.params.dt
        layer.perceive(percept, t)
        motors.append(layer.explore(percept, t, rng))
        percept = robot.step(motors[-1])
    changed = [k for k in range(1, len(motors)) if not np.array_equal(motors[k], motors[k - 1])]
    assert changed and all(k % 3 == 0 for k in changed)
    assert len(seen) == 600 // 3 - 1
    assert layer.actions, "the layer still learns skills with a longer step"
    index = 0
    layer.exploit()
    layer.start(index, percept, 60.0)
    held = []
    for k in range(600, 612):
        t = k * robot.params.dt
        layer.perceive(percept, t)
        motor, _ = layer.execute(percept, t)
        held.append(motor)
        percept = robot.step(motor)
    changed = [k for k in range(1, len(held)) if not np.array_equal(held[k], held[k - 1])]
    assert all(k % 3 == 0 for k in changed)


def statuses(config: SkillConfig, action, extremes, start, percepts) -> list[str]:
    """The status of `action` started at `start` (exploitation, the given extremes) at each of
    `percepts`, one second in."""
    layer = SkillLayer(config)
    layer.extremes = extremes
    layer.actions = [action]
    layer.exploit()
    layer.start(0, start, 0.0)
    return [layer._running.status(p, 1.0, 30.0) for p in percepts]


def test_success_each_keeps_one_features_tolerance_from_being_spent_on_another():
    """Eq. 6.5's W <= C_s (`success = "sum"`) lets the approach succeed with the angle at 0 and the
    distance short by the angle's tolerance; `success = "each"` asks every error to be in its share."""
    from swarm.skill.functions import BoundSkill, ErrorFunction, Extremes, Skill, success_levels

    approach = BoundSkill(Skill((ErrorFunction("angle", "decrease"),
                                 ErrorFunction("distance", "decrease"))), ("object", "object"))
    extremes = Extremes()
    extremes.update({("object", "angle"): -np.pi, ("object", "distance"): 0.3})
    extremes.update({("object", "angle"): np.pi, ("object", "distance"): 5.3})
    t_angle, t_dist = 0.02 * 2 * np.pi, 0.02 * 5.0
    assert success_levels(approach, extremes, 0.02) == pytest.approx((t_angle, 0.3 + t_dist))
    start = {("object", "angle"): 0.5, ("object", "distance"): 3.0}
    short = {("object", "angle"): 0.0, ("object", "distance"): 0.3 + t_dist + 0.1}
    there = {("object", "angle"): 0.05, ("object", "distance"): 0.3 + t_dist - 0.01}
    outcomes = {success: statuses(dataclasses.replace(CONFIG, success=success), approach,
                                  extremes, start, (start, short, there))
                for success in ("sum", "each")}
    assert outcomes["sum"] == [RUNNING, SUCCESS, SUCCESS]
    assert outcomes["each"] == [RUNNING, RUNNING, SUCCESS]


def test_abort_start_lets_a_skill_begun_beyond_c_a_run():
    """C_a comes from the extremes seen: at the farthest distance ever seen from a base, W >= C_a
    at the start and "decrease distance" aborts at once (the thesis' `abort = "calibrated"`);
    with `abort = "start"` it runs, and aborts only if the error grows past where it began."""
    from swarm.skill.functions import BoundSkill, ErrorFunction, Extremes, Skill

    approach = BoundSkill(Skill((ErrorFunction("distance", "decrease"),)), ("yellow",))
    extremes = Extremes()
    for d in (0.2, 4.8):
        extremes.update({("yellow", "distance"): d})
    far = {("yellow", "distance"): 4.8}
    nearer = {("yellow", "distance"): 4.5}
    farther = {("yellow", "distance"): 4.8 + 0.02 * 4.6 + 0.01}
    outcomes = {abort: statuses(dataclasses.replace(CONFIG, abort=abort), approach, extremes,
                                far, (far, nearer, farther))
                for abort in ("calibrated", "start")}
    assert outcomes["calibrated"] == [FAILURE, RUNNING, FAILURE]
    assert outcomes["start"] == [RUNNING, RUNNING, FAILURE]
