"""`swarm bench ...`: what the world, fleets, the experiment runner and each layer cost."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Annotated

import typer

from swarm import config as cfgmod
from swarm.cli.common import ConfigArg, fail, print_rows, user_errors
from swarm.errors import SwarmError

app = typer.Typer(no_args_is_help=True, help="Measure the speed of the world and fleets.")

JsonOpt = Annotated[Path | None, typer.Option("--json", help="Write results here.")]


def _counts(text: str, option: str = "--robots") -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SwarmError(f"{option}: {text!r} is not a comma-separated list of integers") from None
    if not out or min(out) < 1:
        raise SwarmError(f"{option}: {text!r}; give positive counts such as 1,10,20")
    return out


def _fleet_rows(rows: list[dict], json_file: Path | None, title: str) -> None:
    """Ticks per second and real-time factor per robot count; per robot its CPU and memory when
    measured, and the bus mode when some rows ran secure."""
    columns = [("robots", "{robots}"), ("ticks_per_s", "{ticks_per_s:.1f}"), ("rtf", "{rtf:.2f}x")]
    if any("robot_cpu_ms_per_tick" in r for r in rows):
        columns += [("robot CPU ms/tick", "{robot_cpu_ms_per_tick:.2f}"),
                    ("robot MiB", "{robot_rss_mb:.0f}"),
                    ("world CPU ms/tick", "{world_cpu_ms_per_tick:.2f}")]
    if any("secure" in r for r in rows):
        columns.append(("mode", lambda r: "secure" if r.get("secure") else "open"))
    print_rows(rows, columns, title=title, json_file=json_file)


@app.command("world")
@user_errors
def bench_world(
    robots: Annotated[str, typer.Option(help="Robot counts, comma separated.")] = "1,10,20,50",
    seconds: Annotated[float, typer.Option(help="Simulated seconds per count.")] = 10.0,
    json_file: JsonOpt = None,
) -> None:
    """Physics and perception only (no bus): ticks per second and real-time factor."""
    counts = _counts(robots)
    for k, v in {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}.items():
        os.environ.setdefault(k, v)
    from world.bench import bench_world as run

    _fleet_rows(run(counts, seconds=seconds), json_file, "world: physics + perception")


@app.command("fleet")
@user_errors
def bench_fleet(
    config: ConfigArg,
    robots: Annotated[str, typer.Option(help="Robot counts, comma separated.")] = "1,5,10,20",
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds per count.")] = 20.0,
    secure: Annotated[bool, typer.Option(help="Also run each count in secure mode (its cost).")] = False,
    json_file: JsonOpt = None,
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
    _fleet_rows(rows, json_file, f"fleet: {sc.scenario.name}, lockstep, {kind}")


@app.command("soak")
@user_errors
def bench_soak(
    config: ConfigArg,
    wall_seconds: Annotated[float, typer.Option(help="How long to run (wall seconds).")] = 3600.0,
    robots: Annotated[int | None, typer.Option(
        min=1, help="Run this many copies of the config's first robot instead of its robots.")] = None,
    sample_every: Annotated[float, typer.Option(help="Seconds between memory samples.")] = 5.0,
    run_dir: Annotated[Path | None, typer.Option(help="Where to write the run (default: a temporary one).")]
    = None,
    json_file: JsonOpt = None,
) -> None:
    """A realtime run for a long time: control-loop latency percentiles (perception published to
    command received) and each process's memory over time (issue 8: p99 < 10 ms, growth < 10 %)."""
    import tempfile

    from rich.console import Console

    from swarm.fleet.soak import soak

    if not wall_seconds > 0 or not sample_every > 0:
        raise SwarmError("--wall-seconds and --sample-every must be positive")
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
    memory = [{**m, "process": name} for name, m in res["memory"].items()]
    print_rows(memory, [("process", "{process}"), ("samples", lambda m: str(len(m["samples"]))),
                        ("after warm-up MiB", "{baseline_mb:.1f}"), ("last MiB", "{last_mb:.1f}"),
                        ("growth %", "{growth_pct:+.1f}")],
               json_file=json_file, data=res, indent=1, justify="left", console=console)
    if json_file:
        console.print(f"wrote {json_file}")
    raise typer.Exit(0 if res["ok"] else 1)


@app.command("echo")
@user_errors
def bench_echo(
    processes: Annotated[str, typer.Option(help="Echo process counts, comma separated.")] = "10,20",
    seconds: Annotated[float, typer.Option(help="Wall seconds per count.")] = 30.0,
    period: Annotated[float, typer.Option(help="Seconds between ticks (the world's period).")] = 0.1,
    payload: Annotated[int, typer.Option(help="Bytes put per process and tick (a perception's size).")]
    = 1400,
    json_file: JsonOpt = None,
) -> None:
    """The bus's floor under a realtime fleet: a router and N processes that answer each put at
    once, driven as the world drives robots; latency from a tick's first put to each answer
    (compare `swarm bench soak --robots N`)."""
    counts = _counts(processes, "--processes")
    from swarm.fleet.echo import bench_echo as run

    rows = run(counts, seconds=seconds, period=period, payload_bytes=payload)
    print_rows(rows, [("processes", "{processes}"), ("answers", "{answers}"), ("stale", "{stale}"),
                      ("p50 ms", "{all_p50_ms:.2f}"), ("p90 ms", "{all_p90_ms:.2f}"),
                      ("p99 ms", "{all_p99_ms:.2f}"), ("max ms", "{all_max_ms:.2f}"),
                      ("last answer p50 ms", "{last_p50_ms:.2f}"),
                      ("last answer p99 ms", "{last_p99_ms:.2f}")],
               title=f"echo: {payload} bytes per process every {period:g} s, {seconds:g} s per count",
               json_file=json_file)


@app.command("experiment")
@user_errors
def bench_experiment(
    sim_seconds: Annotated[float, typer.Option(help="Simulated seconds per run.")] = 120.0,
    learning_seconds: Annotated[float | None, typer.Option(
        help="Simulated seconds per run of the six learning + imitating robots (default: "
             "--sim-seconds).")] = None,
    jobs: Annotated[int | None, typer.Option(
        min=1, help="Learning runs at a time (default: number of cores).")] = None,
    engine: Annotated[list[str] | None, typer.Option(
        "--engine", help="Engine to measure (repeatable; default: fleet and inproc).")] = None,
    json_file: JsonOpt = None,
) -> None:
    """Wall time per simulated hour per engine (1 robot, a 5-robot fleet, six learning +
    imitating robots with --jobs runs at a time), the runner's overhead per run and the whole
    machine's simulated seconds per wall second."""
    from swarm.experiment.bench import bench_experiment as run

    if not sim_seconds > 0 or (learning_seconds is not None and not learning_seconds > 0):
        raise SwarmError(f"--sim-seconds: {sim_seconds} is out of range; use a positive number")
    engines = tuple(engine or ("fleet", "inproc"))
    bad = [e for e in engines if e not in ("fleet", "inproc")]
    if bad:
        raise SwarmError(f"--engine: {bad[0]!r} is not an engine; use fleet or inproc")
    n_jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    rows = run(sim_seconds, engines=engines, jobs=n_jobs, learning_seconds=learning_seconds)
    print_rows(rows, [("fleet", "{fleet}"), ("engine", "{engine}"), ("robots", "{robots}"),
                      ("jobs", "{jobs}"), ("wall s per simulated hour", "{wall_per_sim_hour_s:.0f}"),
                      ("rtf", "{rtf:.1f}x"), ("overhead per run (s)", "{overhead_s:.2f}"),
                      ("machine: sim s per wall s", "{machine_rate:.1f}")],
               title="experiment runner", json_file=json_file)


@app.command("strategy")
@user_errors
def bench_strategy(
    sizes: Annotated[str, typer.Option(help="Experience sizes, comma separated.")]
    = "1000,5000,10000",
    json_file: JsonOpt = None,
) -> None:
    """Cost of one strategy step (observe + act, heuristics included) at given experience sizes."""
    from swarm.strategy.bench import bench_strategy as run

    counts = _counts(sizes)
    rows = run(tuple(counts), timer=time.perf_counter)
    print_rows(rows, [("interactions", lambda r: str(r.get("size", r.get("interactions")))),
                      ("median ms", "{median_ms:.3f}"), ("p99 ms", "{p99_ms:.3f}"),
                      ("regions", lambda r: str(r.get("regions", "")))],
               title="strategy step (target: median <= 1 ms at 5k interactions)", json_file=json_file)


@app.command("skill")
@user_errors
def bench_skill(
    ticks: Annotated[int, typer.Option(min=1, help="Control ticks to measure.")] = 300,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    budget_ms: Annotated[float | None, typer.Option(help="Wall-time budget per tick (realtime mode); "
                                                    "default: the evaluation caps only.")] = None,
    cpu_time: Annotated[bool, typer.Option(help="Time with the process' CPU clock instead of the wall "
                                           "clock (a busy machine inflates wall-clock tails).")] = False,
    json_file: JsonOpt = None,
) -> None:
    """Cost of one error-minimizer tick (§6.2.3) and its expected error against unbounded COBYLA."""
    from swarm.skill.bench import bench_skill as run

    r = run(seed, timer=time.process_time if cpu_time else time.perf_counter, ticks=ticks,
            budget_s=None if budget_ms is None else budget_ms / 1e3)
    print_rows([r], [("ticks", "{ticks}"), ("median ms", "{median_ms:.3f}"), ("p99 ms", "{p99_ms:.3f}"),
                     ("evaluations", "{evaluations_median:.0f}"), ("gap median", "{gap_median:.2%}"),
                     ("gap p95", "{gap_p95:.2%}"), ("within 5 %", "{within_5pct:.0%}")],
               title="error minimizer per tick (target: median <= 2 ms, p99 <= 10 ms, "
                     "expected error within 5 % of the unbounded optimum)", json_file=json_file, data=r)


@app.command("imitation")
@user_errors
def bench_imitation(
    window: Annotated[int, typer.Option(min=2, help="Observations in the recognised stretch.")] = 200,
    regions: Annotated[int, typer.Option(min=1, help="Regions of the imitator's strategy.")] = 20,
    skills: Annotated[int, typer.Option(min=1, help="Skills (actions) of the imitator.")] = 8,
    reps: Annotated[int, typer.Option(min=1, help="Stretches to recognise.")] = 30,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    json_file: JsonOpt = None,
) -> None:
    """Cost of recognising one observed stretch (§8.4: votes, Viterbi, RETRIEVE, rewards) and of
    watching one robot per tick (transform into its view and preprocessing)."""
    from swarm.imitation.bench import bench_imitation as run

    r = run(seed, timer=time.perf_counter, window=window, regions=regions, skills=skills, reps=reps)
    print_rows([r], [("observations", "{window}"), ("regions", "{regions}"), ("skills", "{skills}"),
                     ("median ms", "{median_ms:.2f}"), ("p99 ms", "{p99_ms:.2f}"),
                     ("Viterbi median ms", "{recognize_median_ms:.2f}"),
                     ("watch us/frame", "{watch_us_per_frame:.0f}")],
               title="imitation: recognise one stretch (target: <= 20 ms for 200 observations, "
                     "20 regions, 8 skills)", json_file=json_file, data=r)


@app.command("affordance")
@user_errors
def bench_affordance(
    rows: Annotated[list[int] | None,
                    typer.Option("--rows", min=1, help="Object rows per network (repeat).")] = None,
    unknown: Annotated[float, typer.Option(help="Fraction of values unknown (⊥).")] = 0.2,
    reps: Annotated[int, typer.Option(min=1, help="Networks learned per size.")] = 5,
    seed: Annotated[int, typer.Option(help="Seed of the workload.")] = 0,
    json_file: JsonOpt = None,
) -> None:
    """Cost of learning one affordance network by structural EM (§9.5) and of D_AN (Eq. 9.29)."""
    from rich.console import Console

    from swarm.affordance.bench import bench_affordance as run

    # [0, 1): typer's min/max bound a closed range
    if not 0.0 <= unknown < 1.0:
        raise fail(f"--unknown must lie in [0, 1), got {unknown}")
    r = run(seed, timer=time.perf_counter, sizes=rows or [100, 500], unknown=unknown, reps=reps)
    print_rows(r["learn"], [("object rows", "{rows}"), ("median ms", "{median_ms:.0f}"),
                            ("max ms", "{max_ms:.0f}"), ("EM iterations", "{iterations_median:.0f}")],
               title=f"affordance: learn one network ({unknown:.0%} unknown), D_AN between two",
               json_file=json_file, data=r)
    Console().print(f"D_AN between two networks: {r['d_an_us']:.1f} us")
