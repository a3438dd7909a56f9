"""Parameters of sporadic imitation (§8): one frozen dataclass, `[robots.imitator]` in a config.

The thesis fixes none of these values (theta_obs "has to be determined empirically", §8.4.2);
every default is ours and says what it does.
"""

from __future__ import annotations

from dataclasses import dataclass

from swarm.params import Params, param


@dataclass(frozen=True)
class ImitationConfig(Params, key="imitator"):
    """How a robot watches the others and what it takes from them (§8.2–8.5)."""

    window: int = param(300, lo=2, hi=100_000, integer=True)
    """N of Eq. 8.2: raw perceptions kept per observed robot (ours: 30 s at 10 Hz, about the
    longest carry across the §8.6 arena)."""
    k: int = param(3, lo=1, hi=1000, integer=True)
    """k nearest stored observations of Eq. 8.17 (Fig. 8.3 uses 3)."""
    theta_obs: float = param(0.005, lo=1e-9, hi=1.0)
    """theta_obs (§8.4.2, Alg. 2): a step whose best vote is below it is not understood (ours)."""
    vote_tolerance: float = param(0.05, lo=0.0, hi=0.5)
    """eps_a of Eq. 8.18: a skill this close to its optimum votes nothing (ours, one for all skills)."""
    change_rate: float = param(1.0, lo=0.0)
    """A significant change of the observed well-being (§8.2): the LED moves faster than this, per
    simulated second, in one step (ours: the default theta_R of Eq. 5.11, so a change is
    significant exactly when the robot's own motivation would call it a transition reward)."""
    monotonic_tolerance: float = param(0.05, lo=0.0)
    """Quasi-monotonic (§8.2): steps against the trend slower than this, per second, are noise
    (ours: half the default excitation of 0.1/s)."""
    calibration_seconds: float = param(10.0, lo=0.0, hi=1e6)
    """Initial calibration of Eq. 8.29: a demonstrator is only watched for this long before it can
    be imitated (§8.5: "an initial calibration phase where ... only observation is allowed")."""
    min_steps: int = param(5, lo=2, hi=100_000, integer=True)
    """Shortest stretch, in observations, worth recognising (ours)."""
    min_trace_steps: int = param(2, lo=1, hi=100_000, integer=True)
    """Fewest understood steps that make a trace (Eq. 8.25; ours). A single step that a skill
    happens to vote for is noise: at a delivery D stands still at the base (no skill progresses)
    and in the tick of the reward it moved a few cm towards another object; with 1 that tick
    became a 0.1-s "approach object" that took the black base's 10,000 (measured, ctf3 seed 2:
    every black delivery r1 and r2 imported in 400 s)."""
    max_gap: int = param(5, lo=0, hi=100_000, integer=True)
    """Ticks a demonstrator may be out of view before its window is cleared (ours)."""
    tail_steps: int = param(10, lo=0, hi=100_000, integer=True)
    """The step of a rewarding change is often one no skill explains (a delivered object leaves
    the gripper and the view): a tail of at most this many not-understood steps at the end of
    the stretch is added to the last recognised interaction, so its reward is not lost (ours)."""
    tail_at_goal: bool = param(True, choices=(False, True))
    """True (ours): trailing not-understood steps in which the last recognised interaction's
    skill stays at its optimum (within `vote_tolerance`, where Eq. 8.18 gives it no vote) count
    as that interaction waiting for its outcome, beyond `tail_steps`. The hand-made "approach
    the nearest object" creeps the last 3-4 s before its grasp with the object within 5 % of its
    optimum: no skill votes there, the collection's reward came 3.4 s after the recognised
    approach ended, and no collection was ever imported (ch8_three_bases, imitation, seed 1:
    every one of 106 imports in 400 s a carry to a base, none an approach to an object). False:
    only `tail_steps` (the earlier rule)."""
    calibration: str = param("drift", choices=("drift", "range"))
    """The scale of Eq. 8.29, mu_hat = mu^D x scale^I / scale^D: "range" is the thesis' running
    (max - min) of each robot's LED; "drift" (ours, default) the median rate of each robot's
    continuous LED changes. Why: the ranges depend on what each robot happened to earn, so with
    "range" a robot that had delivered to the 10,000 base once imported another robot's 20 for a
    low base as 9,771 (measured, ctf3 seed 2). For robots of one design the drifts are equal and
    the scale is 1; robots that show well-being on other scales are rescaled by their drift.
    Without a drift measured yet the scale is 1."""
    held: str = param("gripper", choices=("gripper", "geometry"))
    """What a demonstrator holds: "gripper" (ours, default) what the world shows of its jaws
    (closed on an object); "geometry" an object between its jaws as the imitator's own body
    judges it, the imitator's only means when the jaws cannot be seen
    (`Imitator.demonstrator_view` says what changed)."""
    applicable_votes: bool = param(True, choices=(False, True))
    """Votes only from skills that apply in the demonstrator's state (ours, default): a step
    that starts with D holding an object gets no vote from a skill that needs an empty gripper
    (`Goal.free_gripper`). False: every skill votes on every step, as Eq. 8.18 reads."""
    condense: str = param("action", choices=("action", "region"))
    """What one imported interaction is. "region": one per run of equal regions of the
    recognised path (Eq. 8.24 as printed, the earlier reading), so a carry the imitator watches
    through several of its regions becomes several pieces. "action" (ours, default): the
    consecutive pieces explained by the same skill are one interaction, from where the skill was
    first recognised to where it ended, as the imitator's own skills run: an own interaction
    lasts until its skill ends and the strategy does not choose again at region boundaries
    (swarm/robot/learning.py). Why: a piece "approach yellow" from one holding region into
    another, with no reward, says Q(s, yellow) = gamma V(s'), and V(s') is the best action's
    value there, black's; so pieces let cheap bases inherit the value of choosing black later,
    which the imitator's own "approach yellow" cannot do. Measured (ch8_three_bases, imitation,
    seed 1, 3,000 s): 605 imported yellow holding -> holding pieces (median 2.5 s) against one
    of the robots' own; in holding regions after a robot's first black delivery Q(yellow) was
    above Q(black) with black tried more than three times and not always failing in 49 of 166
    decisions (alone: 11 of 148)."""
    min_reward: float = param(1.0, lo=0.0)
    """A recognised trace is imported when its approximated transition rewards (Eq. 5.11: the
    significant changes, not the steady reward rate) sum to at least this in absolute value
    (§8.5: "the approximated rewards are a valid indicator for the usefulness"; ours)."""
