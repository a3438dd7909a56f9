"""`swarm up`, `demo`, `view`, `replay`, `status` and the single processes of a fleet (`router`,
`world`, `robot`): start, supervise, watch and replay fleets, and run them across machines."""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from collections import Counter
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
from swarm.rundir import ANIMATION, ARENA, CONFIG, SNAPSHOT, RunDir

UntilExploredOpt = Annotated[bool, typer.Option(
    help="Stop when every robot says it is done: each explorer has tried every object it can reach "
         "(§9.7.2, swarm/robot/explorer.py); --sim-seconds, if given, caps the run.")]


@user_errors
def up(
    config: ConfigArg,
    seed: SeedOpt = None,
    sim_seconds: Annotated[float | None, typer.Option(
        help="Stop after this many simulated seconds.")] = None,
    wall_seconds: Annotated[float | None, typer.Option(
        help="Stop after this many wall-clock seconds.")] = None,
    episodes: Annotated[int | None, typer.Option(
        min=1, help="Stop when every robot has delivered this many objects.")] = None,
    until_explored: UntilExploredOpt = False,
    realtime: Annotated[bool, typer.Option(help="Step at wall-clock pace (default: lockstep).")]
    = False,
    run_dir: Annotated[Path | None, typer.Option(
        help="Where to write the run (default: runs/<scenario>-<time>).")] = None,
    listen: Annotated[str | None, typer.Option(
        help="Router endpoint (default tcp/127.0.0.1:7447, or a free port if taken).")] = None,
    quiet: Annotated[bool, typer.Option(help="No live table; only the final summary.")] = False,
    secure: Annotated[bool, typer.Option(
        help="Secure mode: per-process credentials in RUN_DIR/secrets, authentication, default-deny "
             "ACL (as [bus.security] enabled = true).")] = False,
    engine: Annotated[str, typer.Option(
        help="fleet: a router, a world process and one process per robot; inproc: the same "
             "lockstep run in this process (same seed, same events and knowledge), no bus.")]
    = "fleet",
) -> None:
    """Start the embedded router, the world and one process per robot, and supervise them
    (or, with --engine inproc, run the same lockstep run in one process)."""
    from rich.console import Console
    from rich.live import Live

    from swarm.bus.session import check_endpoint
    from swarm.fleet.spawn import die_with_parent
    from swarm.fleet.supervisor import Supervisor
    from swarm.fleet.table import fleet_table

    die_with_parent()  # as a run of `swarm experiment run`: gone with the runner
    if sim_seconds is not None and wall_seconds is not None:
        raise SwarmError("give either --sim-seconds or --wall-seconds, not both")
    for name, v in (("--sim-seconds", sim_seconds), ("--wall-seconds", wall_seconds)):
        if v is not None and not v > 0:
            raise SwarmError(f"{name}: {v} is out of range; use a positive number of seconds")
    from swarm.fleet.inproc import ENGINES

    if engine not in ENGINES:
        raise SwarmError(f"--engine: {engine!r} is not an engine; use {' or '.join(ENGINES)}")
    if engine == "inproc":
        for flag, given in (("--realtime", realtime), ("--wall-seconds", wall_seconds is not None),
                            ("--listen", listen is not None), ("--secure", secure)):
            if given:
                raise SwarmError(f"{flag} needs the fleet engine (--engine inproc runs lockstep "
                                 "without a bus)")
        if sim_seconds is None and episodes is None and not until_explored:
            raise SwarmError("--engine inproc needs --sim-seconds, --episodes or --until-explored (it "
                             "has no Ctrl-C supervisor to stop it)")
    if listen:
        check_endpoint(listen)
    sc = load_scenario(config, seed, realtime)
    seed_v = sc.scenario.seed
    rd = run_dir or Path("runs") / f"{sc.scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    files = RunDir(rd)
    if files.holds_run():
        raise SwarmError(f"--run-dir {rd} already holds a run ({files.events.name}); pick a new directory")
    try:
        rd.mkdir(parents=True, exist_ok=True)
        files.logs.mkdir(exist_ok=True)
    except OSError as e:
        raise SwarmError(f"--run-dir {rd}: cannot create it ({e.strerror})") from None
    if engine == "inproc":
        import json as _json

        from swarm.fleet import inproc

        if sc.world.clock != "lockstep":
            raise SwarmError(f"{config}: world.clock = {sc.world.clock!r}; --engine inproc runs "
                             "lockstep only")
        import signal
        import threading

        stop = threading.Event()
        got: list[int] = []

        def on_signal(signum, _frame) -> None:
            got.append(signum)
            stop.set()

        old = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            inproc.run(sc, seed_v, sim_seconds=sim_seconds, episodes=episodes, run_dir=rd, stop=stop,
                       until_explored=until_explored)
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
        _print_summary(Console(soft_wrap=True), _json.loads(files.summary.read_text()))
        raise typer.Exit(128 + got[0] if got else 0)
    logging.basicConfig(filename=files.log("supervisor"), level=logging.INFO,
                        format="%(asctime)s supervisor %(name)s %(levelname)s %(message)s")
    console = Console(soft_wrap=True)
    sup = Supervisor(sc, rd, seed=seed_v, sim_seconds=sim_seconds, wall_seconds=wall_seconds,
                     listen=listen, episodes=episodes, secure=secure, until_explored=until_explored)
    if quiet or not console.is_terminal:
        code = sup.run()
    else:
        last = [0.0]
        with Live(console=console, refresh_per_second=4, transient=False) as live:
            def update(s) -> None:
                now = time.monotonic()
                if now - last[0] >= 0.25:
                    last[0] = now
                    live.update(fleet_table(s))

            sup.on_update = update
            code = sup.run()
            live.update(fleet_table(sup))
    _print_summary(console, sup.summary)
    raise typer.Exit(code)



def _print_summary(console, s: dict) -> None:
    d = s["deliveries"]
    per_base = ", ".join(f"{b} {n}" for b, n in d["per_base"].items())
    per_robot = ", ".join(f"{r} {n}" for r, n in d["per_robot"].items())
    state = "completed" if s["completed"] else ("interrupted" if s["interrupted"] else "FAILED")
    console.print(f"run {state}: {s['sim_seconds']:.1f} simulated s in {s['wall_seconds']:.1f} "
                  f"wall s ({s['rtf']:.1f}x real time), {s['ticks']} ticks, seed {s['seed']}")
    console.print(f"deliveries: {d['total']} (per base: {per_base}; per robot: {per_robot})")
    console.print(f"late commands: {s['late_commands']['total']}, restarts: "
                  f"{sum(s['restarts'].values())}, dropped messages: "
                  f"{s['dropped_messages']['world'] + sum(s['dropped_messages']['robots'].values())}")
    for f in s["failures"]:
        console.print(f"[red]failure:[/] {f}")
    console.print("wrote:")
    for name, path in s["files"].items():
        console.print(f"  {name:8s} {path}")


DEMO_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "demo.toml"


@user_errors
def demo(
    seed: Annotated[int, typer.Option(min=0, help="Root seed.")] = 1,
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds.")] = 900.0,
    run_dir: Annotated[Path | None, typer.Option(
        help="Where to write the run (default: runs/demo-<time>).")] = None,
    gif: Annotated[bool, typer.Option(help=f"Draw the run as an animated GIF ({ANIMATION}).")] = True,
    view: Annotated[bool, typer.Option(help="Serve the live view of the run (swarm view).")] = True,
    port: Annotated[int, typer.Option(help="Port of the live view.")] = 8080,
) -> None:
    """Six robots that learn their strategy and imitate each other on §8.6.1's field
    (configs/demo.toml), run in this process at lockstep speed; then what they learned, the run
    directory and an animated GIF of it."""
    import json as _json

    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from swarm.experiment.learned import render, what_was_learned
    from swarm.fleet import inproc

    if not sim_seconds > 0:
        raise SwarmError(f"--sim-seconds: {sim_seconds} is out of range; use a positive number")
    where = [DEMO_CONFIG, Path.cwd() / "configs" / "demo.toml"]
    found = next((p for p in where if p.is_file()), None)
    if found is None:
        raise SwarmError(f"no configs/demo.toml (looked in {', '.join(str(p.parent) for p in where)}); "
                         "run from the repository")
    sc = load_scenario(found, seed, False)
    rd = run_dir or Path("runs") / f"demo-{time.strftime('%Y%m%d-%H%M%S')}"
    files = RunDir(rd)
    if files.holds_run():
        raise SwarmError(f"--run-dir {rd} already holds a run ({files.events.name}); pick a new directory")
    try:
        files.logs.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SwarmError(f"--run-dir {rd}: cannot create it ({e.strerror})") from None
    console = Console(soft_wrap=True)
    console.print(f"{len(sc.robots)} learning, imitating robots on §8.6.1's field: red and "
                  "yellow pay 20, black 10,000 (far away); "
                  f"{sim_seconds:.0f} simulated s, seed {sc.scenario.seed}")
    server = _demo_view(rd, port, console) if view else None
    stop = threading.Event()
    old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                      TimeElapsedColumn(), console=console, transient=True) as bar:
            task = bar.add_task("simulating", total=sim_seconds, info="")

            def on_tick(run, _perceptions) -> None:
                if run.ticks % 50 == 0:
                    got = Counter(e.base for e in run.deliveries())
                    bar.update(task, completed=run.sim_seconds,
                               info=" ".join(f"{b} {n}" for b, n in sorted(got.items())))

            inproc.run(sc, sc.scenario.seed, sim_seconds=sim_seconds, run_dir=rd, stop=stop,
                       on_tick=on_tick)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        if server is not None:
            server.should_exit = True
    data = what_was_learned(rd)
    render(data, console)
    files.learned.write_text(_json.dumps(data, indent=1))
    if gif:
        from swarm.fleet.replay import animate

        n = animate(rd, files.animation, max_frames=150)
        console.print(f"animation: {files.animation} ({n} frames)")
    summary = _json.loads(files.summary.read_text())
    console.print(f"run directory: {rd} ({summary['sim_seconds']:.0f} simulated s in "
                  f"{summary['wall_seconds']:.0f} wall s); `swarm view {rd}` plays it again, "
                  f"`swarm imitation {rd}` shows what each robot recognised of the others")


def _demo_view(run_dir: Path, port: int, console):
    """Serve `swarm view` of the demo's run directory (followed as it is written) in a thread;
    the uvicorn server, or None (with a note) when the port is taken."""
    import socket

    from swarm.view.feed import RunDirFeed
    from swarm.view.server import make_app

    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            console.print(f"(live view: port {port} is taken; give --port, or --no-view)")
            return None
    import uvicorn

    server = uvicorn.Server(uvicorn.Config(make_app(RunDirFeed(run_dir)), host="127.0.0.1",
                                           port=port, log_level="warning", lifespan="on"))
    threading.Thread(target=server.run, name="view", daemon=True).start()
    deadline = time.monotonic() + 10.0
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    console.print(f"watch it live: http://127.0.0.1:{port}/")
    return server


@user_errors
def view(
    run_dir: Annotated[Path | None, typer.Argument(
        help="A run directory to play (truth, status, events); without it, attach to a live fleet.")]
    = None,
    connect: Annotated[str, typer.Option(help="Router endpoint of the live fleet.")]
    = "tcp/127.0.0.1:7447",
    fleet: Annotated[str | None, typer.Option(
        help="Fleet name (bus.fleet); default: the config's, or the only fleet found.")] = None,
    config: Annotated[Path | None, typer.Option(
        help=f"The live fleet's scenario (or its run's {CONFIG}): arena and bases to draw.")]
    = None,
    host: Annotated[str, typer.Option(help="Address to serve the page on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=1, max=65535, help="Port to serve the page on.")] = 8080,
    max_fps: Annotated[float, typer.Option(help="Live frames per second per page, at most.")] = 10.0,
    follow: Annotated[bool, typer.Option(
        help="With RUN_DIR: show the run live as it is written, instead of playing it.")] = False,
    connect_timeout: ConnectTimeoutOpt = 5.0,
    zenoh_config: ZenohCfgOpt = None,
) -> None:
    """Serve a web page that shows a fleet live (arena, robots with LED and trail, per-robot
    table, event ticker) or plays a recorded run with play, pause and seek. Read-only: it only
    subscribes (secure mode: --zenoh-config RUN_DIR/secrets/monitor.json5 --fleet NAME)."""
    from swarm.view.feed import LiveFeed, Recording, RunDirFeed
    from swarm.view.server import serve

    if not max_fps > 0:
        raise SwarmError(f"--max-fps: {max_fps} is out of range; use a positive number")
    import socket

    with socket.socket() as s:
        try:
            s.bind((host, port))
        except OSError as e:
            raise SwarmError(f"--port {port}: cannot serve on {host}:{port} ({e.strerror}); "
                             "give another --port") from None
    if run_dir is not None and follow:
        if not run_dir.is_dir():
            raise SwarmError(f"{run_dir}: no such run directory")
        source = RunDirFeed(run_dir)
        what = f"run {run_dir} as it is written"
    elif run_dir is not None:
        source = Recording(run_dir)
        what = f"run {run_dir}"
    else:
        sc = cfgmod.load(config) if config is not None else None
        name = fleet or (sc.bus.fleet if sc is not None else None)
        if name is None:
            from swarm.bus.node import Node
            from swarm.bus.session import client_spec

            spec = client_spec(connect, connect_timeout=connect_timeout, config_file=zenoh_config)
            with Node(spec, "default") as node:
                found = node.fleets()
            if len(found) != 1:
                raise fail(f"{len(found)} fleets at {connect} ({', '.join(found) or 'none'}); "
                            "name one with --fleet", 1)
            name = found[0]
        source = LiveFeed(connect, name, sc, str(zenoh_config) if zenoh_config else None,
                          connect_timeout)
        source.start()  # an unreachable router is a one-line error here, not a server traceback
        what = f"fleet {name} at {connect}"
    url = f"http://{host}:{port}/"
    try:
        serve(source, host, port, max_fps,
              on_ready=lambda: print(f"swarm view: {what} on {url} (Ctrl-C stops)", flush=True))
    except OSError as e:
        raise SwarmError(f"--port {port}: cannot serve on {host} ({e.strerror})") from None


@user_errors
def replay(
    run_dir: Annotated[Path, typer.Argument(help="Directory of a finished lockstep `swarm up` run.")],
    out: Annotated[Path | None, typer.Option(
        help="Where to write the re-run (default: RUN_DIR/replay).")] = None,
    check: Annotated[bool, typer.Option(help="Re-run and compare the events.")] = True,
    gif: Annotated[Path | None, typer.Option(help="Also draw the run as a top-down GIF here.")] = None,
    frames: Annotated[int, typer.Option(min=1, help="At most this many frames in the GIF.")] = 200,
) -> None:
    """Re-run a recorded lockstep run from its config and seed and check that the events match
    (saying where they first differ); --gif draws the run from its recorded truth."""
    from rich.console import Console

    from swarm.fleet.replay import animate, recorded_run, rerun

    console = Console(soft_wrap=True)
    code = 0
    if check:
        recorded_run(run_dir)  # fails before anything starts if the run cannot be replayed
        target = out or run_dir / "replay"
        rc, diff = rerun(run_dir, target)
        if rc != 0:
            raise SwarmError(f"the re-run failed (exit code {rc}); see {RunDir(target).logs}")
        if diff is None:
            console.print(f"replay matches: every event of {run_dir} happened again ({target})")
        else:
            console.print(f"replay differs: {diff.text()} ({target})")
            code = 1
    if gif is not None:
        n = animate(run_dir, gif, max_frames=frames)
        console.print(f"wrote {gif} ({n} frames)")
    raise typer.Exit(code)


# ------------------------------------------------------------------ single processes


def _process_logging(name: str) -> None:
    # Many processes share 2 cores: one BLAS/OpenMP thread each (before numpy is imported).
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    logging.basicConfig(level=logging.INFO,
                        format=f"%(asctime)s {name} %(name)s %(levelname)s %(message)s")


def _stop_on_signals(stop) -> None:
    def handler(signum, frame):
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


