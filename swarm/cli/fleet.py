"""`swarm up`, `demo`, `view` and `replay`: start, supervise, watch and replay fleets (the single
processes of a fleet, to run it across machines, and `status` are in `process`)."""

from __future__ import annotations

import logging
import signal
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Annotated

import typer

from swarm import config as cfgmod
from swarm.cli.common import (
    ConfigArg,
    ConnectTimeoutOpt,
    SeedOpt,
    ZenohCfgOpt,
    fail,
    load_scenario,
    user_errors,
)
from swarm.cli.process import UntilExploredOpt
from swarm.errors import SwarmError
from swarm.rundir import ANIMATION, CONFIG, RunDir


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
    spawn_robots: Annotated[bool, typer.Option(
        help="Start each robot as a new interpreter instead of forking it from a process that "
             "has imported the scientific stack once (slower start-up, the same run).")] = False,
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
                     listen=listen, episodes=episodes, secure=secure, until_explored=until_explored,
                     spawn_robots=spawn_robots)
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
