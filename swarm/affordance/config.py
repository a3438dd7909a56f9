"""Parameters of the choice of whom to imitate (§9), `[robots.affordance]` in a scenario."""

from __future__ import annotations

from dataclasses import dataclass

from swarm.params import Params, param


@dataclass(frozen=True)
class AffordanceConfig(Params, key="affordance"):
    """How a robot chooses its demonstrator (§9.3, Eq. 9.29-9.34)."""

    eta: float = param(0.5, lo=0.0, hi=1.0)
    """Weight of D_struct against D_param in D_AN (Eq. 9.29; §9.7.3 uses 0.5)."""
    threshold: float | None = param(None, lo=0.0, optional=True)
    """Beyond the thesis (§10.3): nobody is imitated when even the nearest robot is farther than
    this D_AN; none by default (the thesis always imitates the nearest)."""
    clustered: bool = param(False, choices=(False, True))
    """One network per object cluster and the cluster-weighted distance (§9.7.4, Eq. 9.32)."""
    min_objects: int = param(1, lo=0, hi=100_000, integer=True)
    """Objects a robot must have been seen exploring before it is compared (ours; with
    `objects = "shared"` objects the imitator explored too)."""
    objects: str = param("shared", choices=("shared", "own"))
    """Rows a compared pair's networks are learned from (ours, the thesis is silent; beside
    Eq. 9.29 in swarm/affordance/distance.py): "shared", the objects both robots were seen
    exploring; "own", all of each robot's rows (the reading before issue 19)."""
    explore_seconds: float = param(0.0, lo=0.0, hi=1e6)
    """A learning robot first runs the exploration behaviours (`controller = "explorer"`) for
    this long, so that every robot has tested and been seen testing the objects' affordances
    before the task starts (§9.7: the robots explore the objects first); 0: no such phase."""
