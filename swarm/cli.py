"""`swarm`: start, supervise and inspect fleets; run single processes across machines; benchmark.

Each command's docstring is its --help. User errors (bad config, port in use, router unreachable,
unknown robot id) print one line and exit with code 2.
"""

from __future__ import annotations

import functools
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
from swarm.errors import SwarmError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Robot swarm that learns and imitates (thesis: Learning and imitation "
                       "in heterogeneous robot groups).")
bench_app = typer.Typer(no_args_is_help=True, help="Measure the speed of the world and fleets.")
app.add_typer(bench_app, name="bench")
experiment_app = typer.Typer(no_args_is_help=True,
                             help="Batch runs over seeds and conditions, with reports.")
app.add_typer(experiment_app, name="experiment")

ConfigArg = Annotated[Path, typer.Argument(help="Scenario TOML file, e.g. configs/ctf3.toml.")]
ConnectOpt = Annotated[list[str] | None, typer.Option(
    "--connect", help="Router endpoint to connect to, e.g. tcp/192.168.1.10:7447.")]
ListenOpt = Annotated[list[str] | None, typer.Option(
    "--listen", help="Endpoint to listen on, e.g. tcp/0.0.0.0:7447.")]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Root seed (default: the config's).")]
ZenohCfgOpt = Annotated[Path | None, typer.Option(
    "--zenoh-config", help="Standard Zenoh json5 config file, applied first.")]
ConnectTimeoutOpt = Annotated[float, typer.Option(
    "--connect-timeout", help="Seconds to keep trying to reach the router.")]


def _fail(msg: str, code: int = 2) -> typer.Exit:
    typer.echo(f"error: {msg}", err=True)
    return typer.Exit(code)


def user_errors(fn):
    """Turn SwarmError into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except SwarmError as e:
            raise _fail(str(e)) from None

    return wrapper


def _load(path: Path, seed: int | None, realtime: bool = False) -> cfgmod.Scenario:
    over: dict = {}
    if seed is not None:
        if seed < 0:
            raise SwarmError(f"--seed: {seed} is out of range; use a non-negative integer")
        over["scenario"] = {"seed": seed}
    if realtime:
        over["world"] = {"clock": "realtime"}
    return cfgmod.load(path, over)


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


def _client_spec(sc: cfgmod.Scenario, connect: list[str] | None, listen: list[str] | None,
                 zenoh_config: Path | None, connect_timeout: float = 5.0):
    from swarm.bus.session import SessionSpec

    connect_eps = tuple(connect or sc.bus.connect or ("tcp/127.0.0.1:7447",))
    return SessionSpec(mode="client" if not listen else "peer", connect=connect_eps,
                       listen=tuple(listen or ()), multicast_scouting=sc.bus.multicast_scouting,
                       config_file=str(zenoh_config) if zenoh_config else sc.bus.zenoh_config,
                       connect_timeout=connect_timeout)


# --------------------------------------------------------------------------- up

UntilExploredOpt = Annotated[bool, typer.Option(
    help="Stop when every robot says it is done: each explorer has tried every object it can reach "
         "(§9.7.2, swarm/robot/explorer.py); --sim-seconds, if given, caps the run.")]



@app.command()
@user_errors
def up(
    config: ConfigArg,
    seed: SeedOpt = None,
    sim_seconds: Annotated[float | None, typer.Option(
        help="Stop after this many simulated seconds.")] = None,
    wall_seconds: Annotated[float | None, typer.Option(
        help="Stop after this many wall-clock seconds.")] = None,
    episodes: Annotated[int | None, typer.Option(
        help="Stop when every robot has delivered this many objects.")] = None,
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
    if episodes is not None and episodes < 1:
        raise SwarmError(f"--episodes: {episodes} is out of range; use a positive integer")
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
    sc = _load(config, seed, realtime)
    seed_v = sc.scenario.seed
    rd = run_dir or Path("runs") / f"{sc.scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if (rd / "events.jsonl").exists():
        raise SwarmError(f"--run-dir {rd} already holds a run (events.jsonl); pick a new directory")
    try:
        rd.mkdir(parents=True, exist_ok=True)
        (rd / "logs").mkdir(exist_ok=True)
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
        _print_summary(Console(soft_wrap=True), _json.loads((rd / "summary.json").read_text()))
        raise typer.Exit(128 + got[0] if got else 0)
    logging.basicConfig(filename=rd / "logs" / "supervisor.log", level=logging.INFO,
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


DEMO_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "demo.toml"


@app.command()
@user_errors
def learned(
    run_dir: Annotated[Path, typer.Argument(help="Directory of a finished `swarm up` run.")],
    bins: Annotated[int, typer.Option(help="Spans of the run for the deliveries over time.")] = 6,
    json_out: Annotated[Path | None, typer.Option("--json", help="Write the summary here.")] = None,
) -> None:
    """What the robots of a run learned: deliveries per base over time, each robot's share of the
    best base after its first delivery there, regions, experience, and whom it imported episodes
    from."""
    import json as _json

    from rich.console import Console

    from swarm.experiment.learned import render, what_was_learned

    data = what_was_learned(run_dir, bins)
    render(data, Console(soft_wrap=True))
    if json_out is not None:
        json_out.write_text(_json.dumps(data, indent=1))


@app.command()
@user_errors
def demo(
    seed: Annotated[int, typer.Option(help="Root seed.")] = 1,
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds.")] = 900.0,
    run_dir: Annotated[Path | None, typer.Option(
        help="Where to write the run (default: runs/demo-<time>).")] = None,
    gif: Annotated[bool, typer.Option(help="Draw the run as an animated GIF (run.gif).")] = True,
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
    sc = _load(found, seed, False)
    rd = run_dir or Path("runs") / f"demo-{time.strftime('%Y%m%d-%H%M%S')}"
    if (rd / "events.jsonl").exists():
        raise SwarmError(f"--run-dir {rd} already holds a run (events.jsonl); pick a new directory")
    try:
        (rd / "logs").mkdir(parents=True, exist_ok=True)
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
    (rd / "learned.json").write_text(_json.dumps(data, indent=1))
    if gif:
        from swarm.fleet.replay import animate

        n = animate(rd, rd / "run.gif", max_frames=150)
        console.print(f"animation: {rd / 'run.gif'} ({n} frames)")
    summary = _json.loads((rd / "summary.json").read_text())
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


@app.command()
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
        help="The live fleet's scenario (or its run's config.toml): arena and bases to draw.")]
    = None,
    host: Annotated[str, typer.Option(help="Address to serve the page on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="Port to serve the page on.")] = 8080,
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

    if not 0 < port < 65536:
        raise SwarmError(f"--port: {port} is out of range; use 1-65535")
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
            from swarm.bus.session import SessionSpec

            spec = SessionSpec(mode="client", connect=(connect,), connect_timeout=connect_timeout,
                               config_file=str(zenoh_config) if zenoh_config else None)
            with Node(spec, "default") as node:
                found = node.fleets()
            if len(found) != 1:
                raise _fail(f"{len(found)} fleets at {connect} ({', '.join(found) or 'none'}); "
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


@app.command()
@user_errors
def replay(
    run_dir: Annotated[Path, typer.Argument(help="Directory of a finished lockstep `swarm up` run.")],
    out: Annotated[Path | None, typer.Option(
        help="Where to write the re-run (default: RUN_DIR/replay).")] = None,
    check: Annotated[bool, typer.Option(help="Re-run and compare the events.")] = True,
    gif: Annotated[Path | None, typer.Option(help="Also draw the run as a top-down GIF here.")] = None,
    frames: Annotated[int, typer.Option(help="At most this many frames in the GIF.")] = 200,
) -> None:
    """Re-run a recorded lockstep run from its config and seed and check that the events match
    (saying where they first differ); --gif draws the run from its recorded truth."""
    from rich.console import Console

    from swarm.fleet.replay import animate, recorded_run, rerun

    console = Console(soft_wrap=True)
    if frames < 1:
        raise SwarmError(f"--frames: {frames} is out of range; use a positive integer")
    code = 0
    if check:
        recorded_run(run_dir)  # fails before anything starts if the run cannot be replayed
        target = out or run_dir / "replay"
        rc, diff = rerun(run_dir, target)
        if rc != 0:
            raise SwarmError(f"the re-run failed (exit code {rc}); see {target / 'logs'}")
        if diff is None:
            console.print(f"replay matches: every event of {run_dir} happened again ({target})")
        else:
            console.print(f"replay differs: {diff.text()} ({target})")
            code = 1
    if gif is not None:
        n = animate(run_dir, gif, max_frames=frames)
        console.print(f"wrote {gif} ({n} frames)")
    raise typer.Exit(code)


@app.command()
@user_errors
def debug(
    config: Annotated[Path, typer.Argument(help="Scenario TOML, or an experiment TOML with --condition.")],
    seed: SeedOpt = None,
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds to run.")] = 600.0,
    condition: Annotated[str | None, typer.Option(
        help="With an experiment file: the condition whose scenario to run.")] = None,
    robot: Annotated[list[str] | None, typer.Option(
        "--robot", help="Record only these robots' decisions (default: every learner).")] = None,
    out: Annotated[Path | None, typer.Option(
        help="Write every decision as a JSON line here.")] = None,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write the summary here.")] = None,
    run_dir: Annotated[Path | None, typer.Option(
        help="Also write the run's files here (truth, events, status: `swarm view` shows them).")] = None,
) -> None:
    """Replay a lockstep run in this process (the fleet's run with the same seed) and record
    every decision of the learning robots: the interaction, its region, the Q values, counts and
    failure rates after it, the next action, splits and merges. Prints per robot the deliveries
    per base, the share of the best base after the first visit, what it did while holding an
    object, how its carries ended and its regions."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.experiment import spec as exspec
    from swarm.fleet.debug import trace

    if sim_seconds <= 0:
        raise SwarmError(f"--sim-seconds: {sim_seconds} is out of range; use a positive number")
    text = config.read_text(encoding="utf-8") if config.is_file() else ""
    if condition is not None or text.lstrip().startswith("[experiment]") or "\n[experiment]" in text:
        ex = exspec.load(config)
        names = [c.name for c in ex.conditions]
        if condition not in names:
            raise SwarmError(f"--condition: {condition!r} is not a condition of {config}; "
                             f"use one of {', '.join(names)}")
        sc = next(c.scenario for c in ex.conditions if c.name == condition)
        seed = sc.scenario.seed if seed is None else seed
    else:
        sc = _load(config, seed)
        seed = sc.scenario.seed
    unknown = [r for r in robot or [] if r not in sc.robot_ids]
    if unknown:
        raise SwarmError(f"--robot: no robot {unknown[0]!r} in the scenario; robots: "
                         f"{', '.join(sc.robot_ids)}")
    summary = trace(sc, seed, sim_seconds, out, robot, run_dir=run_dir)
    console = Console(soft_wrap=True)
    table = Table(title=f"{sc.scenario.name}, seed {seed}, {summary['sim_seconds']:.0f} s "
                        f"(best base {summary['best_base']})")
    for col in ("robot", "deliveries", "best after first", "reward", "while holding",
                "carries (failed)", "regions / splits / merges"):
        table.add_column(col)
    for rid, r in summary["robots"].items():
        hit, later = r["best_after_first"]
        carries = r.get("carries")
        table.add_row(
            rid, ", ".join(f"{b} {n}" for b, n in r["deliveries"].items()),
            f"{hit}/{later}" if later else "-", f"{r['reward']:.0f}",
            ", ".join(f"{a.removeprefix('approach_')} {n}"
                      for a, n in r.get("actions_holding", {}).items()) or "-",
            (f"{carries['n']} ({carries['failed']}"
             + "".join(f", {w} {k}" for w, k in carries["why"].items()) + ")") if carries else "-",
            f"{r['regions']:.0f} / {r['splits']:.0f} / {r['merges']:.0f}" if "regions" in r else "-")
    console.print(table)
    if json_file is not None:
        json_file.write_text(json.dumps(summary, indent=1))
    if out is not None:
        console.print(f"decisions: {out}")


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


# ------------------------------------------------------------------ single processes


@app.command()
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


@app.command()
@user_errors
def world(
    config: ConfigArg,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    seed: SeedOpt = None,
    sim_seconds: Annotated[float | None, typer.Option(help="Stop at this simulated time.")] = None,
    episodes: Annotated[int | None, typer.Option(
        help="Stop when every robot has delivered this many objects.")] = None,
    until_explored: UntilExploredOpt = False,
    realtime: Annotated[bool, typer.Option(help="Step at wall-clock pace.")] = False,
    run_dir: Annotated[Path | None, typer.Option(
        help="Where to write arena.png and the state snapshots (world_state.json).")] = None,
    resume_tick: Annotated[int | None, typer.Option(
        help="Go on from RUN_DIR/world_state.json with the clock at this tick (a restart).")] = None,
    resume: Annotated[bool, typer.Option(
        help="Go on from RUN_DIR/world_state.json at its own tick when there is one, else start "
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
    sc = _load(config, seed, realtime)
    if episodes is not None and episodes < 1:
        raise SwarmError(f"--episodes: {episodes} is out of range; use a positive integer")
    if resume_tick is not None and (run_dir is None or resume_tick < 0):
        raise SwarmError("--resume-tick needs --run-dir (where world_state.json is) and a tick >= 0")
    if run_dir is not None:
        try:
            run_dir.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SwarmError(f"--run-dir {run_dir}: cannot create it ({e.strerror})") from None
    if resume:
        if run_dir is None:
            raise SwarmError("--resume needs --run-dir (where world_state.json is)")
        if resume_tick is None and (run_dir / "world_state.json").exists():
            resume_tick = 0  # the snapshot's own tick (the clock never goes back)
    with Node(_client_spec(sc, connect, listen, zenoh_config, connect_timeout),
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


@app.command()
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
    sc = _load(config, seed, realtime)
    sc.robot(id)  # unknown id: one clear line before touching the bus
    with Node(_client_spec(sc, connect, listen, zenoh_config, connect_timeout),
              sc.bus.fleet) as node:
        RobotProcess(sc, id, node, sc.scenario.seed, restarts, run_dir).run(stop)


@app.command()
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
    from swarm.bus.session import SessionSpec
    from swarm.fleet.monitor import fleet_view
    from swarm.fleet.table import status_table

    if json_file is not None and knowledge is None:
        raise _fail("--json needs --knowledge ID")
    spec = SessionSpec(mode="client", connect=(connect,), connect_timeout=connect_timeout,
                       config_file=str(zenoh_config) if zenoh_config else None)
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
        raise _fail(f"no live process in {where} at {connect}", 1)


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
    raise _fail(f"robot {robot_id!r} did not answer ({where}): not running, no checkpoint yet "
                "(every checkpoint_period simulated seconds), or not allowed to ask", 1)


# ----------------------------------------------------------------------- experiment


@experiment_app.command("run")
@user_errors
def experiment_run(
    experiment: Annotated[Path, typer.Argument(help="Experiment TOML, e.g. "
                                               "configs/experiments/ctf3-nearest-vs-best.toml.")],
    seeds: Annotated[int | None, typer.Option(help="Use seeds 1..N instead of the file's.")]
    = None,
    jobs: Annotated[int | None, typer.Option(help="Runs at a time (default: number of cores).")]
    = None,
    out: Annotated[Path | None, typer.Option(
        help="Output directory (default: runs/experiments/<name>).")] = None,
    condition: Annotated[list[str] | None, typer.Option(
        "--condition", help="Run only this condition (repeatable); the others stay not run.")] = None,
    engine: Annotated[str | None, typer.Option(
        help="inproc (one process per run) or fleet (real processes and a bus); default: the "
             "experiment's `engine` (inproc if it names none).")] = None,
    executor: Annotated[str, typer.Option(
        help="local (J runs at a time on this machine) or dask (every run a task on a Dask "
             "cluster).")] = "local",
    scheduler: Annotated[str | None, typer.Option(
        help="With --executor dask: the scheduler, e.g. tcp://HOST:8786 (default: a local "
             "cluster of --jobs workers).")] = None,
    shared_dir: Annotated[bool, typer.Option(
        help="With --executor dask: the workers see --out at the same path (no copying back).")]
    = False,
    mixed_code: Annotated[bool, typer.Option(
        help="Resume an experiment directory that other code (another commit or other "
             "uncommitted changes) started; the record then says so.")] = False,
) -> None:
    """Run every (condition, seed) as a lockstep run, then write the report. Resumable."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from swarm.experiment import report, runner, spec

    exp = spec.load(experiment)
    if seeds is not None:
        exp = exp.with_seeds(seeds)
    n_jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if n_jobs < 1:
        raise SwarmError(f"--jobs: {n_jobs} is out of range; use a positive integer")
    if engine is not None and engine not in ("inproc", "fleet"):
        raise SwarmError(f"--engine: {engine!r} is not an engine; use inproc or fleet")
    if executor not in ("local", "dask"):
        raise SwarmError(f"--executor: {executor!r} is not an executor; use local or dask")
    if executor != "dask" and (scheduler or shared_dir):
        raise SwarmError("--scheduler and --shared-dir need --executor dask")
    if engine == "inproc" and any(c.scenario.world.clock != "lockstep" for c in exp.conditions):
        raise SwarmError("--engine inproc runs lockstep only; this experiment has a realtime "
                         "condition")
    names = [c.name for c in exp.conditions]
    bad = [c for c in condition or [] if c not in names]
    if bad:
        raise SwarmError(f"--condition: {bad[0]!r} is not a condition of {experiment}; use one of "
                         f"{', '.join(names)}")
    out_dir = out or Path("runs") / "experiments" / exp.name
    console = Console(soft_wrap=True)
    total = len(exp.seeds) * (len(condition) if condition else len(exp.conditions))
    failed = [0]
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("failed {task.fields[failed]}"), TimeElapsedColumn(),
                  TextColumn("eta"), TimeRemainingColumn(), console=console,
                  disable=not console.is_terminal) as progress:
        task = progress.add_task(exp.name, total=total, failed=0)

        def on_result(r) -> None:
            if r.status == "failed":
                failed[0] += 1
            progress.update(task, advance=1, failed=failed[0])

        if executor == "dask":
            from swarm.experiment import dask_executor

            try:
                results = dask_executor.run_experiment(exp, out_dir, n_jobs, on_result, condition,
                                                       engine, scheduler, shared_dir, mixed_code)
            except OSError as e:  # the scheduler cannot be reached
                raise SwarmError(f"--scheduler {scheduler}: {e}") from None
        else:
            results = runner.run_experiment(exp, out_dir, n_jobs, on_result, condition, engine,
                                            mixed_code)
    ran = sum(r.status == "ok" for r in results)
    done = sum(r.status == "done" for r in results)
    console.print(f"{exp.name}: {ran} runs made now, {done} finished earlier, "
                  f"{failed[0]} failed (of {total})")
    for r in results:
        if r.status == "failed":
            console.print(f"[red]failed:[/] {r.spec.condition} seed {r.spec.seed} — see "
                          f"{r.spec.run_dir / 'up.log'}")
    report.build(out_dir)
    _print_report_paths(console, out_dir)
    raise typer.Exit(1 if failed[0] else 0)


@experiment_app.command("report")
@user_errors
def experiment_report(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
) -> None:
    """(Re)build runs.csv, episodes.csv, summary.json, plots and report.md from saved runs."""
    from rich.console import Console

    from swarm.experiment import report

    report.build(directory)
    _print_report_paths(Console(soft_wrap=True), directory)


ObjectsOpt = Annotated[str, typer.Option(
    help="Rows a compared pair's networks are learned on: shared (the objects both robots were seen "
         "exploring) or own (all of each robot's rows); swarm/affordance/distance.py, Eq. 9.29.")]


def _check_objects(objects: str) -> None:
    from swarm.affordance.distance import READINGS

    if objects not in READINGS:
        raise _fail(f"--objects: {objects!r} is not allowed; use {' or '.join(READINGS)}")


@experiment_app.command("affordances")
@user_errors
def experiment_affordances(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
    robot: Annotated[str, typer.Option(help="The imitator whose distances are reported.")] = "r1",
    eta: Annotated[list[float] | None,
                   typer.Option(help="Weights of D_struct in D_AN (repeat; default Tab. 9.6's).")] = None,
    objects: ObjectsOpt = "shared",
) -> None:
    """Affordance-network distances of one robot to the others over an experiment's runs, beside
    Tab. 9.6 (§9.7.2), with the rows of every robot's table and the edges of its network: writes
    affordances.md and affordances.csv into DIRECTORY."""
    from rich.console import Console

    from swarm.experiment.affordances import ETAS, aggregate, report

    etas = tuple(eta) if eta else ETAS
    bad = [e for e in etas if not 0.0 <= e <= 1.0]
    if bad:
        raise _fail(f"--eta must lie in [0, 1], got {bad[0]}")
    _check_objects(objects)
    result = aggregate(directory, robot, etas, objects)
    md, csv = report(result, f"# Affordance distances of {robot} ({directory.name})\n")
    (directory / "affordances.md").write_text(md)
    (directory / "affordances.csv").write_text(csv)
    console = Console(soft_wrap=True)
    console.print(md)
    console.print(f"wrote:\n  {directory / 'affordances.md'}\n  {directory / 'affordances.csv'}")


@experiment_app.command("demonstrators")
@user_errors
def experiment_demonstrators(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
) -> None:
    """Whom the robots of a mixed group imitated (§9): per condition, the share of imported
    episodes from robots built alike and of alike imitatees, beside chance: writes
    demonstrators.md and demonstrators.csv into DIRECTORY."""
    from rich.console import Console

    from swarm.experiment.demonstrators import aggregate, report

    md, csv = report(aggregate(directory), f"# Whom the robots imitated ({directory.name})\n")
    (directory / "demonstrators.md").write_text(md)
    (directory / "demonstrators.csv").write_text(csv)
    console = Console(soft_wrap=True)
    console.print(md)
    console.print(f"wrote:\n  {directory / 'demonstrators.md'}\n  {directory / 'demonstrators.csv'}")


@experiment_app.command("robustness")
@user_errors
def experiment_robustness(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
    robot: Annotated[str, typer.Option(help="The imitator.")] = "r1",
    episodes: Annotated[int | None, typer.Option(
        help="Episodes (trials) per replay (default §9.7.3's 35; with --clustered 70, §9.7.4: "
             "\"over 65 trials\").")] = None,
    repeats: Annotated[int, typer.Option(help="Replays of each run's table per condition.")] = 10,
    seed: Annotated[int, typer.Option(help="Seed of the replays.")] = 0,
    clustered: Annotated[bool, typer.Option(help="Also the clustered choice (§9.7.4, Fig. 9.17).")] = False,
    unknown: Annotated[list[float] | None,
                       typer.Option(help="Unknown fractions (repeat; default 0 0.1 0.2 0.35).")] = None,
    objects: ObjectsOpt = "shared",
    no_success: Annotated[str, typer.Option(
        help="An episode whose demonstrator has no success to fail at: zero (failure rate 0, no "
             "failure signal) or drop (left out of its run's mean).")] = "zero",
) -> None:
    """§9.7.3's episodes (Fig. 9.16; with --clustered Fig. 9.17) replayed on the affordance tables
    of an experiment's runs, intervals over the runs: writes robustness.md, robustness.csv and
    robustness.png into DIRECTORY."""
    from rich.console import Console

    from swarm.experiment.robustness import (
        CLUSTERED_EPISODES,
        EPISODES,
        FRACTIONS,
        NO_SUCCESS,
        experiment,
        plot,
        report,
    )

    if episodes is None:
        episodes = CLUSTERED_EPISODES if clustered else EPISODES
    _check_objects(objects)
    if no_success not in NO_SUCCESS:
        raise _fail(f"--no-success: {no_success!r} is not allowed; use {' or '.join(NO_SUCCESS)}")
    if episodes < 1 or repeats < 1:
        raise _fail(f"--episodes and --repeats must be at least 1, got {episodes}, {repeats}")
    runs = sorted(p for p in (directory / "runs").glob("*/seed-*") if (p / "knowledge").is_dir())
    if not runs:
        raise _fail(f"{directory}: no finished runs (runs/<condition>/seed-N/knowledge)")
    fractions = tuple(unknown) if unknown else FRACTIONS
    if any(not 0.0 <= f < 1.0 for f in fractions):
        raise _fail(f"--unknown must lie in [0, 1), got {fractions}")
    result = experiment(runs, robot, episodes, fractions, repeats=repeats, seed=seed, clustered=clustered,
                        objects=objects, no_success=no_success)
    md, csv = report(result, f"# Robustness of the demonstrator choice, {robot} ({directory.name})\n")
    (directory / "robustness.md").write_text(md)
    (directory / "robustness.csv").write_text(csv)
    plot(result, directory / "robustness.png")
    console = Console(soft_wrap=True)
    console.print(md)
    console.print(f"wrote:\n  {directory / 'robustness.md'}\n  {directory / 'robustness.csv'}\n"
                  f"  {directory / 'robustness.png'}")


def _print_report_paths(console, out_dir: Path) -> None:
    console.print("wrote:")
    for name in ("report.md", "summary.json", "runs.csv", "episodes.csv", "plots"):
        console.print(f"  {out_dir / name}")


# ---------------------------------------------------------------------------- bench


def _only(found: dict, robot: str | None, missing: str, empty: str) -> dict:
    """`found` (robot id -> data) cut to `robot` if given; one-line errors naming what is there."""
    if robot is not None:
        if robot not in found:
            raise _fail(f"--robot {robot!r}: {missing}: {', '.join(found) or 'none'}")
        found = {robot: found[robot]}
    if not found:
        raise _fail(empty)
    return found


@app.command()
@user_errors
def affordances(
    run_dir: Annotated[Path, typer.Argument(help="Run directory of a `swarm up`.")],
    robot: Annotated[str | None,
                     typer.Option(help="Whose table (default: every robot that kept one).")] = None,
    eta: Annotated[list[float] | None,
                   typer.Option(help="Weights of D_struct in D_AN (repeat; default Tab. 9.6's "
                                "0.1 0.25 0.5 0.75 0.9).")] = None,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write the distances here.")] = None,
    objects: ObjectsOpt = "shared",
) -> None:
    """What robots found out about affordances (§9.4-9.6): their tables, the affordance network
    they learned for every robot they watched, and the distances to each (Tab. 9.6)."""
    import json

    from rich.console import Console

    from swarm.experiment.affordances import ETAS, compare, describe, tables

    etas = tuple(eta) if eta else ETAS
    bad = [e for e in etas if not 0.0 <= e <= 1.0]
    if bad:
        raise _fail(f"--eta must lie in [0, 1], got {bad[0]}")
    _check_objects(objects)
    found = _only(tables(run_dir), robot, "no affordance table; robots that kept one",
                  f"{run_dir}: no robot of this run kept an affordance table")
    console = Console()
    out = {}
    for rid, table in found.items():
        console.print(f"[bold]{rid}[/]: robots in its table: {', '.join(table.robots())}")
        for r in table.robots():
            ids, rows = table.rows(r)
            unknown = sum(table.unknown(r).values())
            console.print(f"  {r}: {table.explored(r)} objects explored, {len(ids)} in the table, "
                          f"{unknown} tests unknown")
        if rid not in table.robots():
            continue
        nets, dist = compare(table, rid, etas, objects)
        for r, net in nets.items():
            console.print(f"  network of {r}:")
            for line in describe(net):
                console.print(f"    {line}")
        for r, d in dist.items():
            cells = "  ".join(f"eta {e:g}: {v:.3f}" for e, v in d["d_an"].items())
            console.print(f"  D({rid}, {r}) on {d['objects'][0]} / {d['objects'][1]} objects ({objects}): "
                          f"D_struct {d['d_struct']:g}, D_param {d['d_param']:.3f}; {cells}")
        out[rid] = dist
    if json_file:
        json_file.write_text(json.dumps(out, indent=2))


@app.command()
@user_errors
def imitation(
    run_dir: Annotated[Path, typer.Argument(help="Run directory of a `swarm up`.")],
    robot: Annotated[str | None, typer.Option(help="Only this observer.")] = None,
    plot: Annotated[Path | None, typer.Option(help="Draw the timelines of the last stretch each "
                                              "observer recognised of --demonstrator (PNG).")] = None,
    demonstrator: Annotated[str | None, typer.Option(help="Watched robot for --plot (default: the "
                                                     "one of the newest recognition).")] = None,
) -> None:
    """What imitating robots recognised of the others (§8.4): per recognition the watched robot,
    the time span, the timeline of recognised skills (Figs. 8.7, 8.8) and what was imported."""
    from rich.console import Console

    from swarm.experiment.recognition import logs
    from swarm.experiment.recognition import plot as draw

    found = _only(logs(run_dir), robot, "no imitation log; robots that imitate",
                  f"{run_dir}: no robot of this run imitated (imitation = true)")
    console = Console()
    for rid, entries in found.items():
        console.print(f"[bold]{rid}[/]: {len(entries)} recognitions")
        for e in entries:
            seen = ", ".join(f"{a:.1f}-{b:.1f} {lab or '?'}" for a, b, lab in e["timeline"])
            console.print(f"  {e['demonstrator']} {e['t_start']:.1f}-{e['t_end']:.1f} s, "
                          f"{len(e['traces'])} traces, {e['imported']} imported: {seen}")
    if plot is not None:
        newest = max((e for es in found.values() for e in es), key=lambda e: e["t_end"], default=None)
        who = demonstrator or (newest["demonstrator"] if newest else None)
        last = {rid: [e for e in es if e["demonstrator"] == who] for rid, es in found.items()}
        last = {rid: es[-1] for rid, es in last.items() if es}
        if not last:
            raise _fail(f"--demonstrator {who!r}: no observer recognised anything of it")
        draw(plot, last, f"What the observers recognised of {who} (cf. Figs. 8.7, 8.8)")
        console.print(f"  plot  {plot}")


def _counts(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SwarmError(f"--robots: {text!r} is not a comma-separated list of integers") from None
    if not out or min(out) < 1:
        raise SwarmError(f"--robots: {text!r}; give positive counts such as 1,10,20")
    return out


def _bench_output(rows: list[dict], json_file: Path | None, title: str) -> None:
    import json

    from rich.console import Console
    from rich.table import Table

    t = Table(title=title)
    secure = any("secure" in r for r in rows)
    per_robot = any("robot_cpu_ms_per_tick" in r for r in rows)
    extra = ["robot CPU ms/tick", "robot MiB", "world CPU ms/tick"] if per_robot else []
    for col in ("robots", "ticks_per_s", "rtf", *extra, *(["mode"] if secure else [])):
        t.add_column(col, justify="right")
    for r in rows:
        cells = ([f"{r['robot_cpu_ms_per_tick']:.2f}", f"{r['robot_rss_mb']:.0f}",
                  f"{r['world_cpu_ms_per_tick']:.2f}"] if per_robot else [])
        t.add_row(str(r["robots"]), f"{r['ticks_per_s']:.1f}", f"{r['rtf']:.2f}x", *cells,
                  *([("secure" if r.get("secure") else "open")] if secure else []))
    Console().print(t)
    if json_file:
        json_file.write_text(json.dumps(rows, indent=2))


@bench_app.command("world")
@user_errors
def bench_world(
    robots: Annotated[str, typer.Option(help="Robot counts, comma separated.")] = "1,10,20,50",
    seconds: Annotated[float, typer.Option(help="Simulated seconds per count.")] = 10.0,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Physics and perception only (no bus): ticks per second and real-time factor."""
    counts = _counts(robots)
    for k, v in {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}.items():
        os.environ.setdefault(k, v)
    from world.bench import bench_world as run

    _bench_output(run(counts, seconds=seconds), json_file, "world: physics + perception")


@bench_app.command("fleet")
@user_errors
def bench_fleet(
    config: ConfigArg,
    robots: Annotated[str, typer.Option(help="Robot counts, comma separated.")] = "1,5,10,20",
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds per count.")] = 20.0,
    secure: Annotated[bool, typer.Option(help="Also run each count in secure mode (its cost).")] = False,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
    controller: Annotated[str | None, typer.Option(
        help="The robots' controller, e.g. learning (default: the config's first robot's).")] = None,
    skills: Annotated[str | None, typer.Option(
        help="With --controller learning: scripted (hand-made) or learned skills.")] = None,
    imitation: Annotated[bool | None, typer.Option(
        "--imitation/--no-imitation", help="The robots imitate (§8).")] = None,
) -> None:
    """Lockstep fleets of N copies of the config's first robot as real processes: ticks per
    second, real-time factor, and per robot its CPU per tick and memory."""
    counts = _counts(robots)
    from swarm.fleet.bench import bench_fleet as run

    sc = cfgmod.load(config)
    over = {k: v for k, v in (("controller", controller), ("skills", skills),
                              ("imitation", imitation)) if v is not None}
    rows = run(sc, counts, sim_seconds=sim_seconds, **over)
    if secure:
        rows += run(sc, counts, sim_seconds=sim_seconds, secure=True, **over)
    kind = ", ".join(f"{k} {v}" for k, v in over.items()) or sc.robots[0].controller
    _bench_output(rows, json_file, f"fleet: {sc.scenario.name}, lockstep, {kind}")


@bench_app.command("soak")
@user_errors
def bench_soak(
    config: ConfigArg,
    wall_seconds: Annotated[float, typer.Option(help="How long to run (wall seconds).")] = 3600.0,
    robots: Annotated[int | None, typer.Option(
        help="Run this many copies of the config's first robot instead of its robots.")] = None,
    sample_every: Annotated[float, typer.Option(help="Seconds between memory samples.")] = 5.0,
    run_dir: Annotated[Path | None, typer.Option(help="Where to write the run (default: a temporary one).")]
    = None,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """A realtime run for a long time: control-loop latency percentiles (perception published to
    command received) and each process's memory over time (issue 8: p99 < 10 ms, growth < 10 %)."""
    import json
    import tempfile

    from rich.console import Console
    from rich.table import Table

    from swarm.fleet.soak import soak

    if not wall_seconds > 0 or not sample_every > 0:
        raise SwarmError("--wall-seconds and --sample-every must be positive")
    if robots is not None and robots < 1:
        raise SwarmError(f"--robots: {robots} is out of range; use a positive integer")
    sc = cfgmod.load(config)
    with tempfile.TemporaryDirectory(prefix="swarm-soak-") as tmp:
        res = soak(sc, run_dir or Path(tmp), wall_seconds, robots, sample_every)
    console = Console(soft_wrap=True)
    lat = res["latency_ms"]
    console.print(f"soak: {res['scenario']}, {res['robots']} robots, realtime, {wall_seconds:g} wall s "
                  f"({res['sim_seconds']:.0f} simulated s), late commands {res['late']}")
    if lat.get("latency_n"):
        console.print(f"control-loop latency over {lat['latency_n']:.0f} commands: p50 "
                      f"{lat['latency_p50_ms']:.2f} ms, p90 {lat['latency_p90_ms']:.2f} ms, p99 "
                      f"{lat['latency_p99_ms']:.2f} ms, max {lat['latency_max_ms']:.2f} ms")
    if lat.get("applied_commands"):
        console.print(f"commands applied {lat['applied_commands']:.0f}, of which answered an older "
                      f"perception (not in by the period's end) {lat['stale_commands']:.0f} "
                      f"({100 * lat['stale_commands'] / lat['applied_commands']:.1f} %)")
    table = Table("process", "samples", "after warm-up MiB", "last MiB", "growth %")
    for name, m in res["memory"].items():
        table.add_row(name, str(len(m["samples"])), f"{m['baseline_mb']:.1f}", f"{m['last_mb']:.1f}",
                      f"{m['growth_pct']:+.1f}")
    console.print(table)
    if json_file:
        json_file.write_text(json.dumps(res, indent=1))
        console.print(f"wrote {json_file}")
    raise typer.Exit(0 if res["ok"] else 1)


@bench_app.command("experiment")
@user_errors
def bench_experiment(
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds per run.")] = 120.0,
    learning_seconds: Annotated[float | None, typer.Option(
        help="Simulated seconds per run of the six learning + imitating robots (default: "
             "--sim-seconds).")] = None,
    jobs: Annotated[int | None, typer.Option(
        help="Learning runs at a time (default: number of cores).")] = None,
    engine: Annotated[list[str] | None, typer.Option(
        "--engine", help="Engine to measure (repeatable; default: fleet and inproc).")] = None,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Wall time per simulated hour per engine (1 robot, a 5-robot fleet, six learning +
    imitating robots with --jobs runs at a time), the runner's overhead per run and the whole
    machine's simulated seconds per wall second."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.experiment.bench import bench_experiment as run

    if not sim_seconds > 0 or (learning_seconds is not None and not learning_seconds > 0):
        raise SwarmError(f"--sim-seconds: {sim_seconds} is out of range; use a positive number")
    engines = tuple(engine or ("fleet", "inproc"))
    bad = [e for e in engines if e not in ("fleet", "inproc")]
    if bad:
        raise SwarmError(f"--engine: {bad[0]!r} is not an engine; use fleet or inproc")
    n_jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if n_jobs < 1:
        raise SwarmError(f"--jobs: {n_jobs} is out of range; use a positive integer")
    rows = run(sim_seconds, engines=engines, jobs=n_jobs, learning_seconds=learning_seconds)
    t = Table(title="experiment runner")
    for col in ("fleet", "engine", "robots", "jobs", "wall s per simulated hour", "rtf",
                "overhead per run (s)", "machine: sim s per wall s"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(r["fleet"], r["engine"], str(r["robots"]), str(r["jobs"]),
                  f"{r['wall_per_sim_hour_s']:.0f}", f"{r['rtf']:.1f}x", f"{r['overhead_s']:.2f}",
                  f"{r['machine_rate']:.1f}")
    Console().print(t)
    if json_file:
        json_file.write_text(json.dumps(rows, indent=2))


@bench_app.command("strategy")
@user_errors
def bench_strategy(
    sizes: Annotated[str, typer.Option(help="Experience sizes, comma separated.")]
    = "1000,5000,10000",
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Cost of one strategy step (observe + act, heuristics included) at given experience sizes."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.strategy.bench import bench_strategy as run

    counts = _counts(sizes)
    rows = run(tuple(counts), timer=time.perf_counter)
    t = Table(title="strategy step (target: median <= 1 ms at 5k interactions)")
    for col in ("interactions", "median ms", "p99 ms", "regions"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(str(r.get("size", r.get("interactions"))), f"{r['median_ms']:.3f}",
                  f"{r['p99_ms']:.3f}", str(r.get("regions", "")))
    Console().print(t)
    if json_file:
        json_file.write_text(json.dumps(rows, indent=2))


@bench_app.command("skill")
@user_errors
def bench_skill(
    ticks: Annotated[int, typer.Option(help="Control ticks to measure.")] = 300,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    budget_ms: Annotated[float | None, typer.Option(help="Wall-time budget per tick (realtime mode); "
                                                    "default: the evaluation caps only.")] = None,
    cpu_time: Annotated[bool, typer.Option(help="Time with the process' CPU clock instead of the wall "
                                           "clock (a busy machine inflates wall-clock tails).")] = False,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Cost of one error-minimizer tick (§6.2.3) and its expected error against unbounded COBYLA."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.skill.bench import bench_skill as run

    if ticks < 1:
        raise _fail("--ticks must be at least 1")
    r = run(seed, timer=time.process_time if cpu_time else time.perf_counter, ticks=ticks,
            budget_s=None if budget_ms is None else budget_ms / 1e3)
    t = Table(title="error minimizer per tick (target: median <= 2 ms, p99 <= 10 ms, "
                    "expected error within 5 % of the unbounded optimum)")
    for col in ("ticks", "median ms", "p99 ms", "evaluations", "gap median", "gap p95", "within 5 %"):
        t.add_column(col, justify="right")
    t.add_row(str(r["ticks"]), f"{r['median_ms']:.3f}", f"{r['p99_ms']:.3f}",
              f"{r['evaluations_median']:.0f}", f"{r['gap_median']:.2%}", f"{r['gap_p95']:.2%}",
              f"{r['within_5pct']:.0%}")
    Console().print(t)
    if json_file:
        json_file.write_text(json.dumps(r, indent=2))


@bench_app.command("imitation")
@user_errors
def bench_imitation(
    window: Annotated[int, typer.Option(help="Observations in the recognised stretch.")] = 200,
    regions: Annotated[int, typer.Option(help="Regions of the imitator's strategy.")] = 20,
    skills: Annotated[int, typer.Option(help="Skills (actions) of the imitator.")] = 8,
    reps: Annotated[int, typer.Option(help="Stretches to recognise.")] = 30,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Cost of recognising one observed stretch (§8.4: votes, Viterbi, RETRIEVE, rewards) and of
    watching one robot per tick (transform into its view and preprocessing)."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.imitation.bench import bench_imitation as run

    for name, value, low in (("--window", window, 2), ("--regions", regions, 1), ("--skills", skills, 1),
                             ("--reps", reps, 1)):
        if value < low:
            raise _fail(f"{name} must be at least {low}, got {value}")
    r = run(seed, timer=time.perf_counter, window=window, regions=regions, skills=skills, reps=reps)
    t = Table(title="imitation: recognise one stretch (target: <= 20 ms for 200 observations, "
                    "20 regions, 8 skills)")
    for col in ("observations", "regions", "skills", "median ms", "p99 ms", "Viterbi median ms",
                "watch us/frame"):
        t.add_column(col, justify="right")
    t.add_row(str(r["window"]), str(r["regions"]), str(r["skills"]), f"{r['median_ms']:.2f}",
              f"{r['p99_ms']:.2f}", f"{r['recognize_median_ms']:.2f}", f"{r['watch_us_per_frame']:.0f}")
    Console().print(t)
    if json_file:
        json_file.write_text(json.dumps(r, indent=2))


@bench_app.command("affordance")
@user_errors
def bench_affordance(
    rows: Annotated[list[int] | None,
                    typer.Option("--rows", help="Object rows per network (repeat).")] = None,
    unknown: Annotated[float, typer.Option(help="Fraction of values unknown (⊥).")] = 0.2,
    reps: Annotated[int, typer.Option(help="Networks learned per size.")] = 5,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write results here.")] = None,
) -> None:
    """Cost of learning one affordance network by structural EM (§9.5) and of D_AN (Eq. 9.29)."""
    import json

    from rich.console import Console
    from rich.table import Table

    from swarm.affordance.bench import bench_affordance as run

    sizes = rows or [100, 500]
    if min(sizes) < 1:
        raise _fail(f"--rows must be at least 1, got {min(sizes)}")
    if not 0.0 <= unknown < 1.0:
        raise _fail(f"--unknown must lie in [0, 1), got {unknown}")
    if reps < 1:
        raise _fail(f"--reps must be at least 1, got {reps}")
    r = run(seed, timer=time.perf_counter, sizes=sizes, unknown=unknown, reps=reps)
    t = Table(title=f"affordance: learn one network ({unknown:.0%} unknown), D_AN between two")
    for col in ("object rows", "median ms", "max ms", "EM iterations"):
        t.add_column(col, justify="right")
    for row in r["learn"]:
        t.add_row(str(row["rows"]), f"{row['median_ms']:.0f}", f"{row['max_ms']:.0f}",
                  f"{row['iterations_median']:.0f}")
    Console().print(t)
    Console().print(f"D_AN between two networks: {r['d_an_us']:.1f} us")
    if json_file:
        json_file.write_text(json.dumps(r, indent=2))


def main() -> None:
    """Console-script entry point."""
    app(prog_name="swarm")


if __name__ == "__main__":  # pragma: no cover
    main()
    sys.exit(0)
