"""The imitation process end to end on constructed perceptions (§8.2–8.5, pure)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from swarm.imitation.config import ImitationConfig
from swarm.imitation.imitator import Body, Goal, Imitator, progress_matrix
from swarm.imitation.recognize import StrategyView, transition_matrix, view_of
from swarm.protocol import Perception, SeenBase, SeenObject, SeenRobot, SelfState
from swarm.robot.preprocess import collect_observation, factored_perception
from swarm.skill.functions import BoundSkill, ErrorFunction, Skill
from swarm.strategy import Strategy

APPROACH = Skill((ErrorFunction("distance", "decrease"),))
GOALS = [Goal(BoundSkill(APPROACH, ("object",)), 0.34, 8.0), Goal(BoundSkill(APPROACH, ("red",)), 0.6, 8.0)]
BODY = Body(front=0.22, depth=0.12, half_span=0.15)


def _imitator(**overrides) -> Imitator:
    cfg = ImitationConfig(calibration_seconds=1.0, **overrides)
    return Imitator(cfg, "me", BODY, 1.0, lambda p: collect_observation(p, ["red"], 8.0),
                    lambda p: factored_perception(p))


def _strategy() -> Strategy:
    """An imitator that has met objects near and far, held ones and free ones (2 actions)."""
    s = Strategy(3, 2)
    rng = np.random.default_rng(0)
    s.observe(np.array([3.0, 2.0, 0.0]))
    for _ in range(40):
        s.observe(np.array([rng.uniform(0, 4), rng.uniform(0, 4), 0.0]), (0.0, -0.1), 1.0,
                  action=int(rng.integers(2)), rng=rng)
    return s


def _carry(k: int, n: int) -> tuple[Perception, SeenRobot]:
    """Tick k of n: the imitator stands at the origin facing +x; D drives north along x = 3 from
    y = 0 to the red base at (3, 3.5), holding an object in its jaws; it delivers at the end."""
    y = 3.2 * k / (n - 1)
    led = -100.0 - 0.01 * k + (20.0 if k == n - 1 else 0.0)
    d = SeenRobot("d", 3.0, y, 0.0, math.pi / 2, led, "holding")
    held = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, y + 0.28, 0.09, 0.0)
    p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=(held,),
                   bases=(SeenBase("red", 3.0, 3.5, 0.6),), robots=(d,))
    return p, d


def test_progress_matrix_reads_each_goal_and_marks_what_is_not_seen():
    p, _ = _carry(0, 10)
    pc = factored_perception(p)
    f = progress_matrix(GOALS, [pc, {}])
    d_red = math.hypot(3.0, 3.5)
    assert f[0, 1] == pytest.approx((8.0 - d_red) / (8.0 - 0.6))
    assert np.isnan(f[1]).all()


def _watch(imi: Imitator, strategy: Strategy, n: int = 40) -> list:
    imported = []
    for k in range(n):
        p, _ = _carry(k, n)
        own_led = -50.0 - 0.02 * k  # the imitator's own well-being drifts at 0.2/s, D's at 0.1/s
        imported += imi.step(p, own_led, lambda: view_of(strategy), GOALS)
    return imported


def test_a_watched_delivery_is_recognised_as_approach_base_and_imported_with_its_reward():
    imi, strategy = _imitator(), _strategy()
    n = 40
    (ep,) = _watch(imi, strategy, n)
    assert ep.demonstrator == "d"
    assert ep.actions[-1] == 1, "the carry is explained by the imitator's approach-red skill"
    assert ep.observations[0][0] == 0.0, "D holds the object (judged with the imitator's jaws)"
    r_total = sum(r for r, _ in ep.reward_splits)
    # D's LED rose by 19.99; Eq. 8.29 with the drifts as scales (0.2/s against 0.1/s) doubles it
    assert r_total == pytest.approx(19.99 * 2.0, rel=1e-6)
    assert sum(ep.durations) == pytest.approx(0.1 * (n - 1))
    st = imi.status()
    assert (st["imitation_attempts"], st["imitation_episodes"]) == (1.0, 1.0)
    assert st["imitation_interactions"] == len(ep.actions)
    before = strategy.model.experience.ids().size
    strategy.import_episode(ep.observations, ep.actions, ep.durations, ep.reward_splits, source="imitation:d")
    assert strategy.model.experience.ids().size == before + len(ep.actions) + 1


def test_with_the_thesis_ranges_a_small_own_range_shrinks_the_reward():
    """calibration = "range": Eq. 8.29 with the running min/max. The imitator's own LED spans
    0.78 (it earned nothing), D's 19.99 (its delivery): the delivery is scaled down to 0.78, below
    min_reward, and nothing is imported."""
    imi = _imitator(calibration="range")
    assert _watch(imi, _strategy()) == []
    assert imi.status()["imitation_rejected"] >= 1


def test_the_chooser_hook_decides_whom_to_imitate_and_no_goal_means_no_attempt():
    strategy = _strategy()
    for choose, goals, attempts in ((lambda ids: [], GOALS, 0), (None, [], 0), (None, GOALS, 1)):
        imi = _imitator()
        if choose:
            imi.choose = choose
        for k in range(40):
            p, _ = _carry(k, 40)
            imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), goals)
        assert imi.status()["imitation_attempts"] == attempts


def _deliver(k: int, n: int) -> tuple[Perception, SeenRobot]:
    """As `_carry`, but D stops at the base (y = 3.0, within C_s of red) from tick 36, and at the
    last tick it delivers: the ball leaves its jaws and lies 1 m ahead, nearer than the other
    object (8) that was D's nearest free one all along."""
    y = 3.0 * min(k, 36) / 36
    last = k == n - 1
    led = -100.0 - 0.01 * k + (20.0 if last else 0.0)
    d = SeenRobot("d", 3.0, y, 0.0, math.pi / 2, led, "closed" if last else "holding")
    ball = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, y + (1.0 if last else 0.28), 0.09, 0.0)
    other = SeenObject(8, "cylinder", 0.12, 0.18, 1.0, 0.6, -2.0, -2.0, 0.09, 0.0)
    p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=(ball, other),
                   bases=(SeenBase("red", 3.0, 3.5, 0.6),), robots=(d,))
    return p, d


def test_the_delivery_reward_goes_to_the_carrying_skill_not_to_a_new_nearest_object():
    imi, strategy = _imitator(), _strategy()
    imported = []
    for k in range(40):
        p, _ = _deliver(k, 40)
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), GOALS)
    rewarded = [(ep.actions[i], r) for ep in imported for i, (r, _) in enumerate(ep.reward_splits) if r > 1]
    assert rewarded and all(a == 1 for a, _ in rewarded), rewarded


def _deliver_standing(k: int, n: int) -> tuple[Perception, SeenRobot]:
    """D reaches the red base at tick 36 and stands there, the ball still in its jaws; in the last
    tick it delivers and rolls 5 cm back, towards the other object (its nearest free one): one
    step that "approach object" votes for, with the reward in it (seen in ctf3)."""
    y = 3.0 * min(k, 36) / 36 - (0.05 if k == n - 1 else 0.0)
    led = -100.0 - 0.01 * k + (20.0 if k == n - 1 else 0.0)
    d = SeenRobot("d", 3.0, y, 0.0, math.pi / 2, led, "holding")
    ball = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, y + 0.28, 0.09, 0.0)
    other = SeenObject(8, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, -3.0, 0.09, 0.0)
    p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=(ball, other),
                   bases=(SeenBase("red", 3.0, 3.5, 0.6),), robots=(d,))
    return p, d


@pytest.mark.parametrize("min_trace_steps, rewarded_action", [(1, 0), (2, 1)])
def test_a_lone_voted_step_at_the_delivery_does_not_take_its_reward(min_trace_steps, rewarded_action):
    """With traces of one step (min_trace_steps = 1) the delivery tick becomes "approach object"
    and takes the reward; by default that step is noise and the reward goes, through the tail,
    to the carry."""
    imi, strategy = _imitator(min_trace_steps=min_trace_steps), _strategy()
    imported = []
    for k in range(40):
        p, _ = _deliver_standing(k, 40)
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), GOALS)
    rewarded = [ep.actions[i] for ep in imported for i, (r, _) in enumerate(ep.reward_splits) if r > 1]
    assert rewarded == [rewarded_action]


def _grasp(k: int, n: int) -> tuple[Perception, SeenRobot]:
    """D drives north along x = 3 to the ball at (3, 2); from tick 32 the ball is between its
    jaws (as the imitator's body judges it) but D has not closed them yet: it creeps on, pushing
    the ball, towards the other object (8) ahead, and closes them in the last tick, when its LED
    shows the collection (10). The red base lies behind it."""
    y = 1.7 * k / 32 if k <= 32 else 1.7 + 0.05 * (k - 32)
    led = -100.0 - 0.01 * k + (10.0 if k == n - 1 else 0.0)
    d = SeenRobot("d", 3.0, y, 0.0, math.pi / 2, led, "holding" if k == n - 1 else "open")
    ball = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, max(2.0, y + 0.3), 0.09, 0.0)
    other = SeenObject(8, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, 4.5, 0.09, 0.0)
    p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=(ball, other),
                   bases=(SeenBase("red", 3.0, -3.5, 0.6),), robots=(d,))
    return p, d


@pytest.mark.parametrize("applicable_votes", [True, False])
def test_approach_object_explains_no_step_that_starts_with_the_object_held(applicable_votes):
    """The collection's reward belongs to the approach that ends holding the ball. While D holds
    it (by the imitator's jaws) and creeps towards the next object, the imitator's own "approach
    object" does not apply (its skill ends at once when it starts holding); when it votes anyway
    (the reading of Eq. 8.18 alone) it takes the 10 as a holding -> holding interaction, the
    self-loop that raised Q(approach object | holding) above the far base in ch8_three_bases.
    (Judged by geometry: with the jaws seen, D holds nothing until it closes them.)"""
    goals = [replace(GOALS[0], c_a=3.0, free_gripper=True), GOALS[1]]
    imi, strategy = _imitator(applicable_votes=applicable_votes, held="geometry"), _strategy()
    imported = []
    for k in range(38):
        p, _ = _grasp(k, 38)
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), goals)
    rewarded = [(ep.actions[i], bool(ep.observations[i][0] == 0.0), bool(ep.observations[i + 1][0] == 0.0))
                for ep in imported for i, (r, _) in enumerate(ep.reward_splits) if r > 1]
    if applicable_votes:
        assert rewarded == [(0, False, True)], "approach object, from free to holding"
    else:
        assert (0, True, True) in rewarded, rewarded


@pytest.mark.parametrize("held", ["gripper", "geometry"])
def test_a_carry_whose_object_the_imitator_cannot_see_is_still_a_carry(held):
    """D carries to red as in `_carry`, but its object lies beyond the imitator's sight (it is
    not in the imitator's perception); the world shows D's jaws closed on an object. Read from
    the jaws, D holds one all along; judged by geometry, D drives to red empty-handed and the
    delivery's reward lands on an empty -> empty interaction (in ch8_three_bases: "approach
    black" from empty to empty, 10,000 in under a second)."""
    imi, strategy = _imitator(held=held), _strategy()
    imported = []
    for k in range(40):
        p, d = _carry(k, 40)
        p = replace(p, objects=())
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), GOALS)
    (ep,) = imported
    assert ep.actions[-1] == 1
    holding = [bool(o[0] == 0.0) for o in ep.observations]
    assert all(holding[:-1]) if held == "gripper" else not any(holding), holding


def _two_region_view() -> StrategyView:
    """An imitator whose holding observations fall into two regions by the held object's
    distance to red: 10 beyond 1.7 m, 11 nearer (every pair's T uniform, two actions)."""
    d = np.linspace(0.2, 3.4, 17)
    obs = np.stack([np.zeros_like(d), d, np.zeros_like(d)], axis=1)
    labels = np.where(d > 1.7, 10, 11)
    return StrategyView((10, 11), obs, labels, np.ones(3), transition_matrix((10, 11), 2, lambda *a: 0.0))


@pytest.mark.parametrize("condense", ["action", "region"])
def test_a_carry_through_two_regions_is_one_interaction_as_the_imitators_own(condense):
    """D carries to red through both of the imitator's holding regions. Piece by piece (Eq.
    8.24 as printed) that is a rewardless "approach red" from region 10 into region 11 and the
    rewarded rest; merged by skill (the default) it is one carry from 10, as the imitator's own
    approach would be."""
    imi, view = _imitator(condense=condense), _two_region_view()
    imported = []
    for k in range(40):
        p, _ = _carry(k, 40)
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view, GOALS)
    (ep,) = imported
    rewards = [round(r) for r, _ in ep.reward_splits]
    assert sum(ep.durations) == pytest.approx(0.1 * 39)
    if condense == "action":
        assert (ep.actions, rewards) == ((1,), [40])
    else:
        assert (ep.actions, rewards) == ((1, 1), [0, 40])


def _creep(k: int, n: int) -> tuple[Perception, SeenRobot]:
    """D drives north along x = 3 towards the ball at (3, 2) (from 2 m to 0.7 m in 20 ticks),
    then creeps the last 0.35 m in 15 ticks, the ball within 5 % of the approach's optimum, and
    seizes it in the last tick, its LED showing the collection (10): the hand-made approach's
    final crawl into the jaws, 3-4 s in ctf3, which no skill votes for (Eq. 8.18's tolerance)."""
    y = 1.3 * min(k, 20) / 20 + 0.35 * max(0, min(k, n - 2) - 20) / (n - 22)
    last = k == n - 1
    led = -100.0 - 0.01 * k + (10.0 if last else 0.0)
    d = SeenRobot("d", 3.0, y, 0.0, math.pi / 2, led, "holding" if last else "open")
    ball = SeenObject(7, "cylinder", 0.12, 0.18, 1.0, 0.6, 3.0, 2.0, 0.09, 0.0)
    p = Perception(k, 0.1 * k, SelfState(0, 0, "open", False, False), objects=(ball,),
                   bases=(SeenBase("red", 3.0, -3.5, 0.6),), robots=(d,))
    return p, d


@pytest.mark.parametrize("tail_at_goal", [True, False])
def test_the_crawl_at_the_goal_before_a_grasp_keeps_the_collection_with_the_approach(tail_at_goal):
    """The steps in which "approach object" is within its tolerance of the optimum are no vote
    (Eq. 8.18) and 15 of them exceed tail_steps (10): counted as the approach waiting for its
    outcome (tail_at_goal), the collection's 10 is imported with it; otherwise it is lost, and
    an imitator imports carries only (ch8_three_bases seed 1: 106 imports, no collection)."""
    goals = [replace(GOALS[0], free_gripper=True), GOALS[1]]
    imi, strategy = _imitator(tail_at_goal=tail_at_goal), _strategy()
    imported = []
    n = 37
    for k in range(n):
        p, _ = _creep(k, n)
        imported += imi.step(p, -50.0 - 0.02 * k, lambda: view_of(strategy), goals)
    rewarded = [ep.actions[i] for ep in imported for i, (r, _) in enumerate(ep.reward_splits) if r > 1]
    assert rewarded == ([0] if tail_at_goal else [])
