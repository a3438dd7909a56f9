"""When the supervisor (swarm/fleet/supervisor.py) starts a child again, gives it up or fails
the run, and when it takes a robot for hung. Pure: it is given the child's restart count, the
config's rules and the time, and decides; the supervisor acts (tests/fleet/test_supervisor_parts.py).

- A robot that exits (or is killed as hung) is restarted while `restart = "always"` and it has
  had fewer than `restart_limit` restarts; otherwise it is given up: its process stays down, the
  run goes on without it and ends with exit code 1.
- A robot is hung when it was late on every tick of more than `hang_limit` wall seconds, up to
  the newest tick (a status ends the run of late ticks; so does the world losing it).
- The world that exits before the end (no `end` event) is restarted from its snapshot while it
  has had fewer than `world.restart_limit` restarts, unless the supervisor itself terminated it
  (the wall-clock limit); otherwise the run fails.
- The router that exits is restarted up to `ROUTER_RESTARTS` times; then the run fails.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from swarm.config import Scenario

RESTART = "restart"
"""Start the child again."""
GIVE_UP = "give up"
"""Leave the child down and go on without it (the run fails at its end)."""
FAIL_RUN = "fail the run"
"""Stop the run: it has failed."""

ROUTER_RESTARTS = 5
"""Most restarts of the router process in one run."""


@dataclass(frozen=True)
class RestartRule:
    """The rule of one child."""

    restart: bool
    """Whether it is restarted at all (a robot's `restart = "always"`)."""
    limit: int
    """Most restarts in one run."""
    otherwise: str
    """What happens when it is not restarted: GIVE_UP or FAIL_RUN."""
    hang_limit: float | None = None
    """A robot's: wall seconds late without a status before it is taken for hung."""

    def after_exit(self, restarts: int, terminated: bool = False) -> str:
        """RESTART or `otherwise`, for a child that exited after `restarts` restarts;
        `terminated`: the supervisor sent it SIGTERM (it was meant to end)."""
        if self.restart and restarts < self.limit and not terminated:
            return RESTART
        return self.otherwise

    def hung_for(self, late_since: float | None, last_late_tick: int, tick: int,
                 now: float) -> float | None:
        """How long a robot has been hung at monotonic time `now` (None: it is not): late
        since `late_since` (None: not late), its newest late tick `last_late_tick` at most one
        tick before the newest one seen (`tick`), for more than `hang_limit` seconds."""
        if self.hang_limit is None or late_since is None or tick - last_late_tick > 1:
            return None
        late_for = now - late_since
        return late_for if late_for > self.hang_limit else None


ROUTER_RULE = RestartRule(True, ROUTER_RESTARTS, FAIL_RUN)


@dataclass(frozen=True)
class RestartPolicy:
    """The rules of one fleet, read from its scenario."""

    world: RestartRule
    robots: dict[str, RestartRule]
    truth_every: int
    """The world's truth period, in ticks (for where a restarted world resumes)."""
    router: RestartRule = ROUTER_RULE

    @classmethod
    def of(cls, sc: Scenario) -> RestartPolicy:
        robots = {}
        for rid in sc.robot_ids:
            rc = sc.robot(rid)
            robots[rid] = RestartRule(rc.restart == "always", rc.restart_limit, GIVE_UP, rc.hang_limit)
        return cls(RestartRule(True, sc.world.restart_limit, FAIL_RUN), robots, sc.world.truth_every)

    def resume_tick(self, seen_ticks: Iterable[int]) -> int:
        """The tick a restarted world resumes at: after any tick a robot may have perceived (the
        newest event, truth or status tick, `seen_ticks`: truth and status are lossy), plus one
        truth period, plus the tick whose perceptions may be out while its truth is not yet
        (realtime)."""
        return max(seen_ticks) + self.truth_every + 1


def wall_limit_reached(started: float | None, now: float, wall_seconds: float | None) -> bool:
    """Whether the world, started at monotonic time `started` (None: not yet), has run its
    `wall_seconds` (None: no limit) at `now`: then the supervisor terminates it."""
    return wall_seconds is not None and started is not None and now - started >= wall_seconds


def world_code_fails_run(code: int | None, failures: list[str], interrupted: bool) -> bool:
    """Whether the world's exit code at the end fails a run that had no failure yet."""
    return code not in (0, None) and not failures and not interrupted


def exit_status(signalled: int | None, failures: list[str]) -> int:
    """The supervisor's exit code: 128 + the signal that stopped it, 1 on a failure, else 0."""
    if signalled is not None:
        return 128 + signalled
    return 1 if failures else 0
