"""Parameters of the skill layer (§6, values of §7.3 where the thesis has one): one frozen dataclass.

A robot's `[robots.skill]` table fills it (validated by `swarm.params`). The layer derives the
parameters of its parts from it (`ManagerParams`, `ModelParams`, `MinimizerParams`, each
`from_config`), which declare the fields they share with it by `inherit`: one bound each. §7.3 fixes the
degrees of freedom (2: forward speed and turn rate), the control function ("decrease"), the
features (angle and distance to the object and the goal), the model kinds (polynomial up to
degree 10, RBF with smoothing 0.001); everything else is our choice and says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from swarm.params import Invalid, Params, param

FEATURES = ("angle", "distance", "height")
OWN_MOTION = ("v", "w")
CONTROLS = ("decrease", "increase", "keep")
MODEL_KINDS = ("poly", "rbf")


@dataclass(frozen=True)
class SkillConfig(Params, key="skill"):
    """The skill layer of one robot (§6); defaults from §7.3 where the thesis has one."""

    features: tuple[str, ...] = param(FEATURES[:2], choices=FEATURES)
    """Perceptual features ID_p of every object in I_a (§6.1.3, Eq. 7.6: angle and distance;
    "height" adds objects' heights and the held object, for recognising lifting, §8.4.3)."""
    own_motion: tuple[str, ...] = param(OWN_MOTION, choices=OWN_MOTION)
    """The robot's own measured forward speed "v" and yaw rate "w", given to the prediction
    models as extra inputs (ours; not in I_a, never a skill target: the wheels need ~3 control
    ticks to reach a commanded yaw rate, so the next perception depends on the current motion;
    see swarm/skill/models.py). Empty: the models see S(t) and M(t) only, as Def. 6.6."""
    controls: tuple[str, ...] = param(("decrease",), choices=CONTROLS)
    """Control functions of the skill language (§6.3; §7.3: only "decrease", Eq. 7.5)."""
    max_errors: int = param(2, lo=1, hi=4, integer=True)
    """Largest number of error functions in a generated skill (Def. 6.4; ours)."""
    interest_window: int = param(20, lo=2, hi=10_000, integer=True)
    """n of the interestingness condition, Eq. 6.6 (ours)."""
    interest_ratio: float = param(4.0, lo=1.0)
    """How many times the variance must grow to count as "much smaller before" in Eq. 6.6 (ours)."""
    reliable_after: int = param(3, lo=1, hi=1000, integer=True)
    """Consecutive successes after which a skill is reliable and notified (§6.2.1.3; ours)."""
    max_attempts: int = param(30, lo=1, hi=100_000, integer=True)
    """Training attempts after which an unreliable skill is given up (ours: exploration must end)."""
    tolerance: float = param(0.02, lo=0.0, hi=0.2)
    """Fraction of a feature's observed range by which C_s and C_a move inward (§6.2: "a small
    tolerance"; ours). Measured on ctf1, learned skills, seeds 1-8, 1,800 s: 0.05 lets "decrease
    distance to object" succeed ~0.4 m short of the jaws (22 deliveries in seeds 1-6); 0.02 and
    0.01 gave 33 and 34 there, 43 each over seeds 1-8."""
    tolerance_of: str = param("range", choices=("range", "value", "extreme"))
    """What `tolerance` is a fraction of at the success end: "range" the feature's observed range
    (the reading so far), "value" (ours) the extremal value itself where a "decrease" goal is an
    extreme other than 0 (the distance to an object: lo = 0.275 m, C_s at 0.28 m), the range
    elsewhere (angles, whose best value 0 lies inside theirs). Measured in ch7 (seeds 1, 3,
    pushes 20-30, success "each"): with "range" the approach to the object succeeded at
    0.35-0.40 m, none of 58 successes with the object between the jaws (they take it at 0.34 m),
    and 40 of them 3-5 cm short; what followed were carries without an object. "value" cures
    that but also puts the goal's distance (its nearest is not 0 either) within 2 % of its
    nearest: seed 1's carries then failed, 83 actions and 193 s a push. "extreme" (ours) takes
    the value only where it stands clear of 0, farther from it than the range's share: the
    object's distance (lo about 0.28 m) succeeds within tolerance x lo, a base's distance (lo a
    few mm) and the angles keep the range's share."""
    held: str = param("lost", choices=("lost", "extreme"))
    """What an action bound to the object sees once its object is in the jaws (a held object is
    no "nearest free object" of I_a): "lost" (so far) the features vanish and the run fails after
    `lost_seconds`, so the grasp that an approach achieved is reported as a failure; "extreme"
    (ours) the held object at the optimum of its features (the thesis' ball stays in view in its
    passive gripper, as near as it comes): the grasp is the approach's success. Only for runs
    started with the gripper empty; the models never learn from it."""
    unperceived: str = param("fail", choices=("fail", "unavailable", "signal", "evidence"))
    """An action whose bound features are not perceived when the strategy decides (the object
    it is bound to is in the jaws, out of view or gone): "fail" (so far) it may be chosen and
    fails at once, a failure the strategy records from that state; "unavailable" (ours, as
    `unseen_target` for the hand-made skills) it is not offered, a failed precondition rather
    than a test of the skill (cf. the "⊥" of Valid_j, §9.2). Measured on ctf1 (seed 17, pushes
    20-30, learned_held0): in the holding regions every action bound to the object failed at
    once and the §5.6 wait made each cost 2.1 s; P_f, driven by those failures, explored in 85 %
    of the decisions there. "signal" (ours) is "unavailable" that keeps the failure heuristic's
    evidence: when the greedy action of the robot's region cannot start, the strategy records
    it as tried and failed in one control period, standing still (what "fail" records when it
    exploits, without the robot spending the wait on it). With "unavailable" the region's
    greedy action is never tried where it cannot start, so its failure rate cannot show that
    the region mixes holding and not: measured on ctf1, learned_stall, seed 20, one region to
    the end, whose greedy "approach the object" (Q 0.21) held V for the holding states too; the
    self-loop "decrease angle(yellow)" (one step, nothing changes, Q = gamma^d V = 0.17) then
    beat the carry "decrease distance(yellow)" (0.04) and was chosen 133 times, 19.5 a push.
    At full size it does not pay (docs/results/ch7-round-rear): the recorded failures also raise
    the failure rates that P_f reads, and exploration took 91-143 s of the late pushes in seeds
    6 and 12 (56.5 s a push against 44.0 s without it, 11.4 regions against 4.25).
    "evidence" (ours) is "signal" whose recorded failures P_f does not read: they are stored as
    masked rows (swarm/strategy/experience.py), which the heuristics, the statistics and the
    values see as any other row, while P_f's failure rate counts the executed traces only.
    All 20 seeds (docs/results/ch7-round-rear, `learned_evidence_held`): 45.8 s [38.1, 53.6] a
    push over pushes 25-30, median 43.6 s, 14 of 20 within 1.5x of manual, 5.9 regions, 0.64 of
    the experience in regions of one kind (holding or not), against 44.0 s, 14 of 20, 4.25 and
    0.54 with "unavailable"."""
    evidence_of: str = param("unperceived", choices=("unperceived", "masked", "best"))
    """Which greedy actions that cannot start `unperceived = "evidence"` records: "unperceived"
    (ours) those whose bound features are not perceived (an action bound to the held object,
    the distinction a learner must find), "masked" every masked one, also those masked because
    their goal holds already (`satisfied`). Measured with "masked" (ch7_round_rear,
    learned_evidence at c010baf, seed 9): 160 of the 687 rows were masked, most of them in
    regions without a holding state, and the failure heuristic split on them to 30 regions of
    about 23 rows each (112 s a push); all 20 seeds 56.7 s a push, 11 of 20, 15.3 regions.
    "best" (ours): at every decision the unperceived action of highest Q, greedy or not, so that
    a region whose greedy action can start holding and not (ch7, seed 17: "decrease
    angle(yellow)" in a region 8 % holding) still shows that the held object's actions fail
    there."""
    success: str = param("sum", choices=("sum", "each"))
    """When a running skill has succeeded. "sum": W <= C_s (Eq. 6.5, the thesis). "each" (ours):
    every error function at or below its own share of C_s, so that one feature's tolerance
    cannot be spent on another (see swarm/skill/layer.py)."""
    abort: str = param("calibrated", choices=("calibrated", "start"))
    """When a running skill aborts. "calibrated": W >= C_a (Eq. 6.5, the thesis). "start" (ours):
    W >= max(C_a, W at the start + the tolerance's share), so that a skill started beyond C_a
    (farther from its goal than ever seen) may still bring the error down (see layer.py)."""
    skill_time_limit: float = param(30.0, lo=0.1, hi=3600.0)
    """Simulated seconds after which a running skill fails (ours)."""
    run_time_limit: float | None = param(None, lo=0.1, hi=3600.0)
    """Simulated seconds after which an action the strategy requested fails (ours); None =
    `skill_time_limit`, which also bounds the training attempts. Measured on ctf1
    (ch7_round_rear, learned_evidence_best, seeds 7 and 15, push 28: 114 and 133 s): the
    approach to an object 4.8-5.6 m away drove at the body's top speed, 0.2 m/s, and was cut at
    30 s 0.36-0.55 m short of it, and a 5.4-m carry likewise; the stall rule (`stall_seconds`)
    already ends the runs that stop closing in. The hand-made skills stop at 180 s
    (swarm/robot/skills.py), after the same finding with a 60-s limit on ctf3. All 20 seeds
    with 180 s (docs/results/ch7-round-rear, learned_run_limit): 45.4 s a push, 15 of 20 within
    1.5x of manual's mean (43.2 s and 14 of 20 with 30 s); explored runs whose goals exclude
    each other now run on too (seeds 11 and 13: 92 and 86 s)."""
    stall_seconds: float | None = param(None, lo=0.1, hi=3600.0)
    """A requested skill whose W has not fallen below its best so far by the tolerance's share of
    its features' ranges for this long fails (ours; None: only success, abort and the time
    limit end it, as so far). Measured on ctf1 (learned_masked, seed 17, pushes 20-30): 452 of
    921 s went to runs that ended at the 30-s limit, nearly all allocations whose goals
    exclude each other ("decrease angle(yellow) + decrease distance(object)") or "decrease
    angle + distance" of the base at its centre, where the bearing swings as the distance goes
    to 0."""
    lost_seconds: float = param(1.0, lo=0.0, hi=3600.0)
    """A running skill whose features have not been perceived for this long fails; one whose
    features are missing when it starts fails at once (ours)."""
    hold_seconds: float = param(1.0, lo=0.0, hi=600.0)
    """A requested skill whose goal holds already when it starts reports success after this long (ours)."""
    satisfied: str = param("hold", choices=("hold", "unavailable"))
    """An action whose goal holds already when the strategy decides: "hold" (so far) it may be
    chosen and succeeds after `hold_seconds`, having changed nothing; "unavailable" (ours) it is
    not offered, as the hand-made skills fail where they do not apply ("approach the object"
    while holding one, "approach a base" empty-handed on it), and with `unperceived = "signal"`
    the greedy action so masked is recorded as tried and failed. Measured on ctf1
    (learned_signal, seed 4, pushes 25-30): in a holding region whose greedy action was
    "decrease angle(yellow)", started with the base dead ahead it succeeded after its hold,
    15.5 times a push and 369 times in all (f = 0, so P_f hardly explored), while the carry
    "decrease distance(yellow)" had been tried 5 times; 41 s of a 69-s push went to carries.
    All 20 seeds (docs/results/ch7-round-rear): 44.0 s a push over pushes 25-30 against 46.4 s,
    14 of 20 seeds within 1.5x of manual against 10."""
    babble_seconds: float = param(120.0, lo=0.0, hi=36_000.0)
    """Pure motor babbling (random commands) at the start of exploration, seconds (ours)."""
    babble_hold: float = param(1.0, lo=0.05, hi=60.0)
    """How long one random babbling command is held, seconds (ours)."""
    rest_seconds: float = param(2.0, lo=0.0, hi=600.0)
    """Babbling between two training attempts, so they start from different states (ours)."""
    train_noise: float = param(0.2, lo=0.0, hi=1.0)
    """Std of the Gaussian noise added to the commands while a skill is trained (ours)."""
    step_seconds: float = param(0.0, lo=0.0, hi=10.0)
    """The skill layer's time step (s): it learns from (S(t), M(t), S(t + step)) and commands a
    new M only every `step`, holding it in between (§6.2.2-6.2.3 speak of "the next time step"
    without a length; ours). 0 = every perception, the control period (the thesis' reading)."""
    exploration_limit: float = param(1800.0, lo=1.0, hi=1e7)
    """Simulated seconds after which the strategy ends exploration if one skill is reliable (ours)."""
    kinds: tuple[str, ...] = param(MODEL_KINDS, choices=MODEL_KINDS)
    """Regression models of the model manager (§7.3: polynomials and RBF)."""
    score_window: int = param(50, lo=1, hi=100_000, integer=True)
    """n of the model score, Eq. 6.8 (ours)."""
    max_degree: int = param(10, lo=1, hi=10, integer=True)
    """Largest polynomial degree (§7.3: ten)."""
    rbf_smoothing: float = param(1e-3, lo=0.0)
    """Smoothing constant rho of the RBF model (§7.3: 0.001)."""
    max_centers: int = param(300, lo=10, hi=5000, integer=True)
    """Most recent samples an RBF model keeps as centres (ours: bounds its cost)."""
    grid: int = param(11, lo=2, hi=101, integer=True)
    """Coarse grid points per actuator of the error minimizer (§6.2.3)."""
    cobyla_maxiter: int = param(3, lo=0, hi=1000, integer=True)
    """Cap on COBYLA's evaluations after the grids (§6.2.3); 0 = grids only."""
    budget_ms: float = param(5.0, lo=0.1, hi=1000.0)
    """Meant as the wall-time budget of one command in realtime mode (§6.2.3 "timeout"), but read
    by nothing: the minimizer's budget is `grid` and `cobyla_maxiter`. Accepted because resolved
    run configs (config.toml) and skill checkpoints carry it."""

    def check(self) -> None:
        check_parts(self)


def check_parts(p: Any) -> None:
    """The rules between the skill table's fields that its parts (ManagerParams, ModelParams)
    need, checked on whichever has the fields, so that a bad table fails at load."""
    names = set(p.__dataclass_fields__)
    if "features" in names and not p.features:
        raise Invalid("features", "[]; give at least one feature name")
    if "controls" in names and not p.controls:
        raise Invalid("controls", "empty; give at least one of " + ", ".join(CONTROLS))
    for name in ("features", "controls"):
        values = getattr(p, name, ())
        if len(set(values)) != len(values):
            raise Invalid(name, f"{list(values)!r} names one twice")
    if {"max_attempts", "reliable_after"} <= names and p.max_attempts < p.reliable_after:
        raise Invalid("max_attempts", f"{p.max_attempts} is below reliable_after {p.reliable_after}; "
                      "no skill could become reliable")
    if "kinds" in names and not p.kinds:
        raise Invalid("kinds", "empty; give at least one of " + ", ".join(MODEL_KINDS))
