"""What `swarm up` starts (swarm/fleet/supervisor.py): the router, the world and one process per
robot, each with its argv, the environment it adds to the supervisor's and its secure-mode
credentials, and the supervisor's own session on the router.

Pure: making a plan starts no process, opens no socket and touches no file (the credentials are
written before, `write_credentials`, and passed in), so it is tested without processes
(tests/fleet/test_supervisor_parts.py). The supervisor plans again when the router's picked port
was taken meanwhile: only the endpoint differs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from swarm.bus.security import Credentials
from swarm.bus.session import SessionSpec, client_endpoint, client_spec
from swarm.config import Scenario
from swarm.fleet.spawn import THREAD_ENV, Child, swarm_argv
from swarm.rundir import RunDir

SESSION_CONNECT_TIMEOUT = 10.0
"""Wall seconds the supervisor's own session tries to reach the router."""


@dataclass(frozen=True)
class ProcessPlan:
    """One process of the fleet: how it is (re)started."""

    name: str
    """"router", "world" or the robot's id."""
    argv: tuple[str, ...]
    log: Path
    credentials: Path | None = None
    """Its secure-mode client (or, the router's, server) config: in `argv` as --zenoh-config."""
    env: dict[str, str] = field(default_factory=lambda: dict(THREAD_ENV))
    """What it has in its environment besides the supervisor's (and the supervisor's pid)."""

    def child(self) -> Child:
        """A supervised child of this plan, not started."""
        return Child(self.name, list(self.argv), self.log, env=dict(self.env))


@dataclass(frozen=True)
class FleetPlan:
    """The processes of one fleet and the supervisor's session."""

    listen: str
    """The router's endpoint."""
    router: ProcessPlan
    world: ProcessPlan
    robots: dict[str, ProcessPlan]
    session: SessionSpec
    """The supervisor's own session, a client of the router."""

    @property
    def connect(self) -> str:
        """The endpoint every client of the fleet connects to."""
        return client_endpoint(self.listen)

    def processes(self) -> list[ProcessPlan]:
        """Router, world, robots: the order they start in."""
        return [self.router, self.world, *self.robots.values()]


def plan_fleet(sc: Scenario, run_dir: Path, *, listen: str, seed: int,
               sim_seconds: float | None = None, episodes: int | None = None,
               until_explored: bool = False, creds: Credentials | None = None) -> FleetPlan:
    """The fleet of scenario `sc` recorded in `run_dir`, its router on `listen`; `creds` in
    secure mode (then bus.zenoh_config is not set: the Supervisor refuses both)."""
    bus = sc.bus
    files = RunDir(run_dir)
    router_args = ["router", "--listen", listen]
    if bus.multicast_scouting:
        router_args.append("--multicast")
    if creds:
        router_args += ["--zenoh-config", str(creds.router)]
    elif bus.zenoh_config:
        router_args += ["--zenoh-config", bus.zenoh_config]
    router = ProcessPlan("router", tuple(swarm_argv(*router_args)), files.log("router"),
                         creds.router if creds else None)

    connect = client_endpoint(listen)
    cfg_path = str(files.config)
    common = ["--connect", connect, "--seed", str(seed)]
    world_args = ["world", cfg_path, *common, "--run-dir", str(run_dir)]
    world_creds = creds.control["world"] if creds else None
    if world_creds:
        world_args += ["--zenoh-config", str(world_creds)]
    if sim_seconds is not None:
        world_args += ["--sim-seconds", str(sim_seconds)]
    if episodes is not None:
        world_args += ["--episodes", str(episodes)]
    if until_explored:
        world_args.append("--until-explored")
    world = ProcessPlan("world", tuple(swarm_argv(*world_args)), files.log("world"), world_creds)

    robots = {}
    for r in sc.robot_ids:
        own = creds.robots[r] if creds else None
        argv = swarm_argv("robot", cfg_path, "--id", r, *common, "--run-dir", str(run_dir),
                          *(["--zenoh-config", str(own)] if own else []))
        robots[r] = ProcessPlan(r, tuple(argv), files.log(f"robot-{r}"), own)

    session = client_spec(connect, connect_timeout=SESSION_CONNECT_TIMEOUT,
                          multicast_scouting=bus.multicast_scouting,
                          config_file=creds.control["supervisor"] if creds else bus.zenoh_config)
    return FleetPlan(listen, router, world, robots, session)
