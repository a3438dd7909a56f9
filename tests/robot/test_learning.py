from __future__ import annotations

import numpy as np

from swarm import config
from swarm.motivation import build
from swarm.protocol import Perception, SeenBase, SeenObject, SelfState, WorldEvent
from swarm.robot.learning import LearningController

SC = config.from_dict({
    "world": {"bases": [{"id": "red", "position": [1.0, 1.0], "value": 20.0},
                        {"id": "black", "position": [-1.0, 1.0], "value": 10000.0}]},
    "robots": [{"id": "r1", "controller": "learning"}],
    "motivation": {"drive": "collect_deliver"}})


def perc(k, gripper="open", events=(), holding=-1):
    return Perception(k, k * 0.1, SelfState(0.0, 0.0, gripper, False, False, holding),
                      objects=(SeenObject(0, "cylinder", 0.12, 0.18, 1.0, 0.6, 1.5, 0.2, 0.09, 0),),
                      bases=(SeenBase("red", 2.0, 0.5, 0.5), SeenBase("black", 0.0, 3.0, 0.5)),
                      events=tuple(events))


def run(seed: int, ticks: int):
    c = LearningController(SC, SC.robots[0], np.random.default_rng(seed))
    m = build(SC.motivation, {"red": 20.0, "black": 10000.0})
    cmds = []
    for k in range(ticks):
        # every 10th tick the skill in progress ends: a pick-up, then a delivery
        holding = (k // 10) % 2 == 1
        events = ()
        if k % 20 == 19:
            events = (WorldEvent("delivered", k, k * 0.1, "r1", 0, "red"),)
        p = perc(k, "holding" if holding else "open", events, 0 if holding else -1)
        cmds.append(c.step(p, m.perceive(p, "r1")))
    return c, cmds


def test_learning_controller_records_interactions_and_commands():
    c, cmds = run(0, 1300)  # skills that never reach their goal time out after 60 s
    st = c.status_extra()
    assert st["experience"] >= 3 and st["regions"] >= 1  # the start and two finished skills
    assert all(-1 <= x <= 1 for cmd in cmds for x in cmd.motor)
    assert c.state().startswith("approach_")


def test_learning_controller_is_deterministic_per_seed():
    a = [cmd for cmd in run(3, 120)[1]]
    b = [cmd for cmd in run(3, 120)[1]]
    assert a == b


def test_the_demonstrator_setting_wires_the_chooser_into_imitation():
    from swarm.affordance.chooser import AffordanceChooser, RandomChooser
    from swarm.protocol import SeenRobot

    for who, kind in (("affordance", AffordanceChooser), ("random", RandomChooser)):
        sc = config.from_dict({**config.to_dict(SC), "robots": [
            {"id": "r1", "controller": "learning", "imitation": True, "demonstrator": who}]})
        c = LearningController(sc, sc.robots[0], np.random.default_rng(0))
        assert isinstance(c.chooser, kind) and c.imitator.choose is c.chooser
        if who == "affordance":
            m = build(sc.motivation, {"red": 20.0, "black": 10000.0})
            for k in range(15):  # d closes its jaws on the object in front of it
                grip = "open" if k < 5 else "holding"
                p = Perception(k, 0.1 * k, SelfState(0.0, 0.0, "open", False, False),
                               objects=(SeenObject(0, "cylinder", 0.12, 0.18, 1.0, 0.6, 1.3, 1.0, 0.09, 0),),
                               robots=(SeenRobot("d", 1.0, 1.0, 0.0, 0.0, 0.0, grip, False),))
                c.step(p, m.perceive(p, "r1"))
            assert c.status_extra()["affordance_tests"] >= 1
            assert "d" in c.knowledge()["affordances"]["rows"]
    plain = LearningController(SC, SC.robots[0], np.random.default_rng(0))
    assert plain.chooser is None and plain.affordances is None


def test_an_affordance_exploration_phase_comes_before_the_task():
    sc = config.from_dict({**config.to_dict(SC), "robots": [
        {"id": "r1", "controller": "learning", "imitation": True, "demonstrator": "affordance",
         "affordance": {"explore_seconds": 5.0}}]})
    c = LearningController(sc, sc.robots[0], np.random.default_rng(0))
    assert c.explorer is not None and c.explorer.observer is c.affordances  # one table
    m = build(sc.motivation, {"red": 20.0, "black": 10000.0})
    states = []
    for k in range(80):
        p = perc(k)
        c.step(p, m.perceive(p, "r1"))
        states.append(c.state())
    # 5 s = 50 ticks of exploring (the explorer's phases), then the strategy's skills
    assert all(s.startswith("affordances:") for s in states[:50])
    assert not any(s.startswith("affordances:") for s in states[50:])
    assert c.explorer is None and c.status_extra()["experience"] >= 1
    assert states[0] == "affordances:choose" and states[1] == "affordances:approach_push"  # it acted


def test_no_exploration_phase_by_default():
    c = LearningController(SC, SC.robots[0], np.random.default_rng(0))
    assert c.explorer is None


def test_the_random_chooser_and_an_exploration_phase_do_not_shift_the_strategys_stream():
    # one fixed child stream per component: the strategy's draws are the same whichever is on
    draws = []
    for extra in ({}, {"imitation": True, "demonstrator": "random"},
                  {"affordance": {"explore_seconds": 30.0}}):
        sc = config.from_dict({**config.to_dict(SC), "robots": [
            {"id": "r1", "controller": "learning", **extra}]})
        c = LearningController(sc, sc.robots[0], np.random.default_rng(7))
        draws.append(c.rng.integers(1 << 30, size=4).tolist())
    assert draws[0] == draws[1] == draws[2]


def test_a_base_never_perceived_is_not_offered_while_another_is_known():
    """`unseen_target = "unavailable"`: approaching black cannot be chosen before black was
    ever perceived (it could only circle blind), and can once it was; "record" offers it."""
    def chosen(unseen: str, see_black_at: int | None) -> tuple[set[str], set[str]]:
        sc = config.from_dict({**config.to_dict(SC), "robots": [
            {"id": "r1", "controller": "learning", "unseen_target": unseen}]})
        c = LearningController(sc, sc.robots[0], np.random.default_rng(1))
        m = build(sc.motivation, {"red": 20.0, "black": 10000.0})
        before, after = set(), set()
        for k in range(2000):
            p = perc(k)
            if see_black_at is None or k < see_black_at:
                p = Perception(p.tick, p.t, p.self_state, objects=p.objects, bases=p.bases[:1])
            c.step(p, m.perceive(p, "r1"))
            (before if see_black_at is None or k < see_black_at else after).add(c.state())
        return before, after

    before, after = chosen("unavailable", 1000)
    assert "approach_black" not in before and {"approach_red", "approach_object"} <= before
    assert "approach_black" in after
    assert "approach_black" in chosen("record", None)[0]


def _learned_controller(skill: dict):
    """A learned-skills controller with the skill options `skill` and two notified actions,
    "decrease distance" of the object and of the red base."""
    from swarm.skill.functions import BoundSkill, ErrorFunction, Skill

    dist = Skill((ErrorFunction("distance", "decrease"),))
    sc = config.from_dict({**config.to_dict(SC), "robots": [
        {"id": "r1", "controller": "learning", "skills": "learned", "skill": skill}]})
    c = LearningController(sc, sc.robots[0], np.random.default_rng(1))
    c.learned.layer.actions += [BoundSkill(dist, ("object",)), BoundSkill(dist, ("red",))]
    c.skills = c.learned.actions()
    return sc, c


def test_learned_actions_whose_object_is_held_are_not_offered_only_when_asked():
    """`skill.unperceived = "unavailable"`: holding, the action bound to the object (not in
    I_a) is masked and the base's is offered; not holding, nothing is masked; "fail" never
    masks."""
    from swarm.robot.preprocess import factored_perception

    for unperceived, held_mask in (("unavailable", [False, True]), ("fail", None)):
        sc, c = _learned_controller({"unperceived": unperceived})
        for holding, expected in ((False, None), (True, held_mask)):
            p = perc(1, "holding" if holding else "open", holding=0 if holding else -1)
            c.learned.percept = factored_perception(p, sc.robots[0].skill.features)
            mask = c._available()
            assert (None if mask is None else mask.tolist()) == expected


def test_signal_records_the_greedy_action_that_cannot_start_as_failed():
    """`skill.unperceived = "signal"`: holding, the region's greedy action (bound to the held
    object) is not offered, and the strategy records it as tried and failed in one control
    period, from and to the same observation; "evidence" the same as a masked row; "unavailable"
    records nothing."""
    from swarm.robot.preprocess import factored_perception

    for unperceived, recorded in (("signal", 1), ("evidence", 1), ("unavailable", 0)):
        sc, c = _learned_controller({"unperceived": unperceived})
        strategy = c.strategies[0]
        strategy.add_actions(2)
        p = perc(1, "holding", holding=0)
        c.learned.percept = factored_perception(p, sc.robots[0].skill.features)
        strategy.observe(c.observation(p))
        assert strategy.greedy_action(c.observation(p)) == 0  # no experience yet: action 0
        assert c._choose(strategy, p) == 1
        exp = strategy.model.experience
        ids = exp.ids()[:-1]  # the rows whose action has been recorded
        assert len(ids) == recorded
        if recorded:
            d, r, _, failed = exp.outcomes(ids)
            assert exp.actions(ids).tolist() == [0] and failed.tolist() == [True]
            assert np.allclose(d, [sc.world.control_period]) and r.tolist() == [0.0]
            assert exp.masked(ids).tolist() == [unperceived == "evidence"]


def test_satisfied_unavailable_masks_the_actions_whose_goal_holds_already():
    """`skill.satisfied = "unavailable"`: with the object at its nearest, "decrease distance
    (object)" is not offered and "decrease distance(red)" is; "hold" offers both."""
    from swarm.robot.preprocess import factored_perception

    for satisfied, expected in (("unavailable", [False, True]), ("hold", None)):
        sc, c = _learned_controller({"satisfied": satisfied})
        p = perc(1)
        c.learned.percept = factored_perception(p, sc.robots[0].skill.features)
        d_obj, d_red = c.learned.percept[("object", "distance")], c.learned.percept[("red", "distance")]
        for d_o, d_r in ((d_obj, 0.1), (d_obj + 3.0, d_red + 3.0)):  # red seen far nearer
            c.learned.layer.extremes.update({("object", "distance"): d_o, ("red", "distance"): d_r})
        mask = c._available()
        assert (None if mask is None else mask.tolist()) == expected


def test_evidence_records_only_the_unperceived_greedy_action_unless_asked():
    """`skill.unperceived = "evidence"`: a greedy action masked because its goal holds already
    (`satisfied = "unavailable"`) is recorded only with `evidence_of = "masked"`."""
    from swarm.robot.preprocess import factored_perception

    for evidence_of, recorded in (("unperceived", 0), ("masked", 1)):
        sc, c = _learned_controller({"unperceived": "evidence", "satisfied": "unavailable",
                                     "evidence_of": evidence_of})
        strategy = c.strategies[0]
        strategy.add_actions(2)
        p = perc(1)
        c.learned.percept = factored_perception(p, sc.robots[0].skill.features)
        d_obj, d_red = c.learned.percept[("object", "distance")], c.learned.percept[("red", "distance")]
        for d_o, d_r in ((d_obj, 0.1), (d_obj + 3.0, d_red + 3.0)):
            c.learned.layer.extremes.update({("object", "distance"): d_o, ("red", "distance"): d_r})
        strategy.observe(c.observation(p))
        assert c._available().tolist() == [False, True] and c.learned.perceived().tolist() == [True, True]
        assert c._choose(strategy, p) == 1
        exp = strategy.model.experience
        ids = exp.ids()[:-1]
        assert len(ids) == recorded and exp.masked(ids).tolist() == [True] * recorded


def test_evidence_of_best_records_the_best_unperceived_action_even_when_not_greedy():
    """`skill.evidence_of = "best"`: holding, the action bound to the held object is recorded as
    a masked failure although the greedy action (the base's) can start."""
    from swarm.robot.preprocess import factored_perception

    sc, c = _learned_controller({"unperceived": "evidence", "evidence_of": "best"})
    strategy = c.strategies[0]
    strategy.add_actions(2)
    p = perc(1, "holding", holding=0)
    c.learned.percept = factored_perception(p, sc.robots[0].skill.features)
    o = c.observation(p)
    strategy.observe(o)
    strategy.observe(o, (5.0, 0.0), 1.0, False, action=1, rng=c.rng)  # the base's action pays
    assert strategy.greedy_action(o) == 1 and c.learned.perceived().tolist() == [False, True]
    n = len(strategy.model.experience)
    c._choose(strategy, p)
    exp = strategy.model.experience
    assert len(exp) == n + 1
    last = exp.ids()[-2]
    assert exp.actions([last]).tolist() == [0] and exp.masked([last]).tolist() == [True]


def test_evidence_with_hand_made_skills_masks_without_recording():
    """`skill.unperceived = "evidence"` with hand-made skills (no bound features) and an unseen
    base masked (`unseen_target = "unavailable"`): the robot goes on choosing, and no masked row
    is recorded, for either reading of `evidence_of`."""
    for evidence_of in ("unperceived", "best"):
        sc = config.from_dict({**config.to_dict(SC), "robots": [
            {"id": "r1", "controller": "learning", "unseen_target": "unavailable",
             "skill": {"unperceived": "evidence", "evidence_of": evidence_of}}]})
        c = LearningController(sc, sc.robots[0], np.random.default_rng(1))
        m = build(sc.motivation, {"red": 20.0, "black": 10000.0})
        for k in range(300):
            p = perc(k)
            p = Perception(p.tick, p.t, p.self_state, objects=p.objects, bases=p.bases[:1])
            c.step(p, m.perceive(p, "r1"))
        exp = c.strategies[0].model.experience
        assert len(exp) > 1 and not exp.masked(exp.ids()).any()
