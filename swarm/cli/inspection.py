"""What the robots of a run did and found out: `swarm affordances` (§9.4-9.6), `swarm imitation`
(§8.4) and `swarm debug` (every decision of the learners, replayed in this process)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from swarm.cli.common import ObjectsOpt, SeedOpt, check_objects, fail, load_scenario, user_errors
from swarm.errors import SwarmError


def _only(found: dict, robot: str | None, missing: str, empty: str) -> dict:
    """`found` (robot id -> data) cut to `robot` if given; one-line errors naming what is there."""
    if robot is not None:
        if robot not in found:
            raise fail(f"--robot {robot!r}: {missing}: {', '.join(found) or 'none'}")
        found = {robot: found[robot]}
    if not found:
        raise fail(empty)
    return found


@user_errors
def affordances(
    run_dir: Annotated[Path, typer.Argument(help="Run directory of a `swarm up`.")],
    robot: Annotated[str | None,
                     typer.Option(help="Whose table (default: every robot that kept one).")] = None,
    eta: Annotated[list[float] | None,
                   typer.Option(min=0.0, max=1.0,
                                help="Weights of D_struct in D_AN (repeat; default Tab. 9.6's "
                                     "0.1 0.25 0.5 0.75 0.9).")] = None,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write the distances here.")] = None,
    objects: ObjectsOpt = "shared",
) -> None:
    """What robots found out about affordances (§9.4-9.6): their tables, the affordance network
    they learned for every robot they watched, and the distances to each (Tab. 9.6)."""
    import json

    from rich.console import Console

    from swarm.experiment.affordances import ETAS, table_lines, tables

    etas = tuple(eta) if eta else ETAS
    check_objects(objects)
    found = _only(tables(run_dir), robot, "no affordance table; robots that kept one",
                  f"{run_dir}: no robot of this run kept an affordance table")
    console = Console()
    out = {}
    for rid, table in found.items():
        head, lines, dist = table_lines(table, rid, etas, objects)
        console.print(f"[bold]{rid}[/]: {head}")
        for line in lines:
            console.print(line)
        if dist is not None:
            out[rid] = dist
    if json_file:
        json_file.write_text(json.dumps(out, indent=2))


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

    from swarm.experiment.recognition import last_recognitions, logs, recognition_lines
    from swarm.experiment.recognition import plot as draw

    found = _only(logs(run_dir), robot, "no imitation log; robots that imitate",
                  f"{run_dir}: no robot of this run imitated (imitation = true)")
    console = Console()
    for rid, entries in found.items():
        head, lines = recognition_lines(entries)
        console.print(f"[bold]{rid}[/]: {head}")
        for line in lines:
            console.print(line)
    if plot is not None:
        who, last = last_recognitions(found, demonstrator)
        if not last:
            raise fail(f"--demonstrator {who!r}: no observer recognised anything of it")
        draw(plot, last, f"What the observers recognised of {who} (cf. Figs. 8.7, 8.8)")
        console.print(f"  plot  {plot}")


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
        sc = load_scenario(config, seed)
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
    for rid, r in summary["robots"].items():
        imp = r.get("imports")
        if imp:
            credit = "; ".join(f"{b}: " + ", ".join(f"{k} {n}" for k, n in sorted(
                row.items(), key=lambda kv: -kv[1])) for b, row in sorted(imp["credited"].items()))
            console.print(f"{rid} imported {imp['episodes']} episodes ({imp['interactions']} "
                          f"interactions); the others' deliveries it credited to: {credit}")
    if json_file is not None:
        json_file.write_text(json.dumps(summary, indent=1))
    if out is not None:
        console.print(f"decisions: {out}")
