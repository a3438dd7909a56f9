"""`swarm router`, `world`, `robot` and `status`: the single processes of a fleet, to run it across
machines (`swarm up` starts the same ones on one machine), and a look at the live ones."""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Annotated

import typer

from swarm import config as cfgmod
from swarm.cli.common import (
    ConfigArg,
    ConnectOpt,
    ConnectTimeoutOpt,
    ListenOpt,
    SeedOpt,
    ZenohCfgOpt,
    fail,
    load_scenario,
    user_errors,
)
from swarm.errors import SwarmError
from swarm.rundir import ARENA, SNAPSHOT, RunDir

UntilExploredOpt = Annotated[bool, typer.Option(
    help="Stop when every robot says it is done: each explorer has tried every object it can reach "
         "(§9.7.2, swarm/robot/explorer.py); --sim-seconds, if given, caps the run.")]


def _process_logging(name: str) -> None:
    # Many processes share 2 cores: one BLAS/OpenMP thread each (before numpy is imported).
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    logging.basicConfig(level=logging.INFO,
                        format=f"%(asctime)s {name} %(name)s %(levelname)s %(message)s")


def _stop_on_signals(stop) -> None:
    """SIGTERM and SIGINT call `stop` once. A supervised child can get SIGTERM several times in a
    row (PR_SET_PDEATHSIG is sent again each time its parent thread exits while the supervisor's
    threads die one by one), and a second handler run inside the first one's `Event.set` waited
    for the lock the first held, forever: seen as `swarm robot` and `swarm world` still running
    after their supervisor's SIGKILL (tests/integration/test_faults.py), their stacks three
    nested handlers deep in `Event.set`."""
    fired = []

    def handler(signum, frame):
        if fired:
            return
        fired.append(signum)
        stop()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def _bus_spec(sc: cfgmod.Scenario, connect: list[str] | None, listen: list[str] | None,
              zenoh_config: Path | None, connect_timeout: float):
    """The session of `swarm world` / `swarm robot`: the options, else the scenario's [bus]."""
    from swarm.bus.session import client_spec

    return client_spec(connect or sc.bus.connect or ("tcp/127.0.0.1:7447",), listen=listen or (),
                       multicast_scouting=sc.bus.multicast_scouting,
                       config_file=zenoh_config or sc.bus.zenoh_config,
                       connect_timeout=connect_timeout)


@user_errors
def router(
    listen: ListenOpt = None,
    connect: ConnectOpt = None,
    zenoh_config: ZenohCfgOpt = None,
    multicast: Annotated[bool, typer.Option(help="Enable Zenoh multicast scouting.")] = False,
) -> None:
    """Run a Zenoh router for fleets spread over several machines (Ctrl-C to stop)."""
    from swarm.bus.node import Node
    from swarm.bus.session import SessionSpec
    from swarm.fleet.spawn import die_with_parent

    die_with_parent()  # as `swarm up`'s router: gone with the supervisor
    eps = tuple(listen or ("tcp/0.0.0.0:7447",))
    spec = SessionSpec(mode="router", listen=eps, connect=tuple(connect or ()),
                       multicast_scouting=multicast,
                       config_file=str(zenoh_config) if zenoh_config else None)
    stop = threading.Event()
    _stop_on_signals(stop.set)
    node = Node(spec, "default")
    typer.echo(f"router listening on {', '.join(eps)} (Ctrl-C to stop)")
    stop.wait()
    # Closing a router session can hang when its clients go at the same moment (seen when a test
    # SIGKILLed `swarm up`: the router got its SIGTERM and never exited): close in the background
    # and leave after a grace period either way.
    closer = threading.Thread(target=node.close, daemon=True)
    closer.start()
    closer.join(3.0)
    sys.stdout.flush()
    os._exit(0)


@user_errors
def world(
    config: ConfigArg,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    seed: SeedOpt = None,
    sim_seconds: Annotated[float | None, typer.Option(help="Stop at this simulated time.")] = None,
    episodes: Annotated[int | None, typer.Option(
        min=1, help="Stop when every robot has delivered this many objects.")] = None,
    until_explored: UntilExploredOpt = False,
    realtime: Annotated[bool, typer.Option(help="Step at wall-clock pace.")] = False,
    run_dir: Annotated[Path | None, typer.Option(
        help=f"Where to write {ARENA} and the state snapshots ({SNAPSHOT}).")] = None,
    resume_tick: Annotated[int | None, typer.Option(
        min=0, help=f"Go on from RUN_DIR/{SNAPSHOT} with the clock at this tick (a restart).")] = None,
    resume: Annotated[bool, typer.Option(
        help=f"Go on from RUN_DIR/{SNAPSHOT} at its own tick when there is one, else start "
             "afresh (a world restarted by docker compose).")] = False,
    zenoh_config: ZenohCfgOpt = None,
    connect_timeout: ConnectTimeoutOpt = 5.0,
) -> None:
    """Run the world process (PyBullet) of a fleet, connected to a router."""
    from swarm.bus.node import Node
    from swarm.fleet.spawn import die_with_parent

    die_with_parent()
    _process_logging("world")
    # Signals are handled from the first moment: a SIGTERM while PyBullet builds the arena
    # ends the process cleanly instead of killing it.
    stop = threading.Event()
    running: list = []

    def on_signal() -> None:
        stop.set()
        for wp in running:
            wp.stop()

    _stop_on_signals(on_signal)
    sc = load_scenario(config, seed, realtime)
    if resume_tick is not None and run_dir is None:
        raise SwarmError(f"--resume-tick needs --run-dir (where {SNAPSHOT} is) and a tick >= 0")
    if run_dir is not None:
        try:
            run_dir.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SwarmError(f"--run-dir {run_dir}: cannot create it ({e.strerror})") from None
    if resume:
        if run_dir is None:
            raise SwarmError(f"--resume needs --run-dir (where {SNAPSHOT} is)")
        if resume_tick is None and RunDir(run_dir).snapshot.exists():
            resume_tick = 0  # the snapshot's own tick (the clock never goes back)
    with Node(_bus_spec(sc, connect, listen, zenoh_config, connect_timeout),
              sc.bus.fleet) as node:
        from world.process import WorldProcess

        wp = WorldProcess(sc, node, sc.scenario.seed, sim_seconds, run_dir, episodes, stop,
                          resume_tick=resume_tick, until_explored=until_explored)
        running.append(wp)
        try:
            counters = wp.run()
        finally:
            wp.close()
    logging.getLogger("swarm.world").info("world finished: %s", counters)


@user_errors
def robot(
    config: ConfigArg,
    id: Annotated[str, typer.Option("--id", help="Robot id from the config.")],
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    seed: SeedOpt = None,
    restarts: Annotated[int, typer.Option(help="How often this robot was restarted.")] = 0,
    realtime: Annotated[bool, typer.Option(help="The world runs in realtime mode.")] = False,
    run_dir: Annotated[Path | None, typer.Option(
        help="Run directory: the robot checkpoints its knowledge there and continues from it.")]
    = None,
    zenoh_config: ZenohCfgOpt = None,
    connect_timeout: ConnectTimeoutOpt = 5.0,
) -> None:
    """Run one robot process, connected to a router."""
    from swarm.bus.node import Node
    from swarm.fleet.spawn import die_with_parent
    from swarm.robot.process import RobotProcess

    die_with_parent()
    _process_logging(f"robot-{id}")
    stop = threading.Event()
    _stop_on_signals(stop.set)
    sc = load_scenario(config, seed, realtime)
    sc.robot(id)  # unknown id: one clear line before touching the bus
    with Node(_bus_spec(sc, connect, listen, zenoh_config, connect_timeout),
              sc.bus.fleet) as node:
        RobotProcess(sc, id, node, sc.scenario.seed, restarts, run_dir).run(stop)


@user_errors
def status(
    connect: Annotated[str, typer.Option(help="Router endpoint.")] = "tcp/127.0.0.1:7447",
    fleet: Annotated[str | None, typer.Option(
        help="Fleet name (the config's bus.fleet); default: every fleet found.")] = None,
    wait: Annotated[float, typer.Option(help="Seconds to listen for robot status.")] = 1.5,
    connect_timeout: ConnectTimeoutOpt = 2.0,
    zenoh_config: ZenohCfgOpt = None,
    knowledge: Annotated[str | None, typer.Option(
        help="Ask this robot for its knowledge (its last checkpoint) and print a summary.")] = None,
    json_file: Annotated[Path | None, typer.Option(
        "--json", help="With --knowledge: write the whole checkpoint here.")] = None,
) -> None:
    """List the live processes of a fleet (liveliness tokens) and each robot's last status, or
    (--knowledge ID) what a robot has learned so far (secure mode: --fleet NAME --zenoh-config
    RUN_DIR/secrets/monitor.json5)."""
    from rich.console import Console

    from swarm.bus.node import Node
    from swarm.bus.session import client_spec
    from swarm.fleet.monitor import fleet_view
    from swarm.fleet.table import status_table

    if json_file is not None and knowledge is None:
        raise fail("--json needs --knowledge ID")
    spec = client_spec(connect, connect_timeout=connect_timeout, config_file=zenoh_config)
    console = Console()
    with Node(spec, fleet or "default") as node:
        fleets = [fleet] if fleet else node.fleets()
        if knowledge is not None:
            _print_knowledge(node, fleets, knowledge, wait, json_file, console)
            return
        shown = 0
        for name in fleets:
            view = fleet_view(node, name, wait)
            if view is None:
                continue
            table = status_table(view.alive, view.statuses)
            table.title = f"fleet {name}: live processes"
            console.print(table)
            shown += 1
    if not shown:
        where = f"fleet {fleet!r}" if fleet else "any fleet"
        raise fail(f"no live process in {where} at {connect}", 1)


def _print_knowledge(node, fleets: list[str], robot_id: str, wait: float, json_file: Path | None,
                     console) -> None:
    """`swarm status --knowledge ID`: the robot's last checkpoint, asked for on the bus."""
    from swarm.fleet.monitor import ask_knowledge
    from swarm.robot import checkpoint

    for name in fleets:
        raw = ask_knowledge(node, name, robot_id, timeout=max(wait, 0.5))
        if raw is None:
            continue
        data = checkpoint.parse(raw, robot_id, f"from robot {robot_id}")
        if json_file is not None:
            json_file.write_bytes(raw)
        s = checkpoint.summary(data)
        console.print(f"robot {robot_id} (fleet {name}): knowledge at t = {s['t']:.1f} s "
                      f"(tick {s['tick']}): {', '.join(s['controller']) or 'nothing learned'}")
        for i, st in enumerate(s.get("strategies", [])):
            console.print(f"  strategy {i}: {st['regions']} regions, {st['experience']} interactions, "
                          f"{st['episodes']} episodes, {st['splits']} splits, {st['merges']} merges")
        if "imitation" in s:
            c = s["imitation"]
            console.print(f"  imitation: {c.get('imported_episodes', 0)} episodes imported "
                          f"({c.get('imported_interactions', 0)} interactions) from "
                          f"{c.get('per_demonstrator', {})}")
        if "affordance_rows" in s:
            console.print(f"  affordance table: rows per robot {s['affordance_rows']}")
        if s.get("imitatee") is not None:
            console.print(f"  imitates {s['imitatee']}")
        return
    where = ", ".join(fleets) or "no fleet found"
    raise fail(f"robot {robot_id!r} did not answer ({where}): not running, no checkpoint yet "
                "(every checkpoint_period simulated seconds), or not allowed to ask", 1)
