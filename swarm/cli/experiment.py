"""`swarm experiment ...` (batch runs over seeds and conditions, with their reports) and `swarm
learned` (what the robots of one run learned)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from swarm.cli.common import ObjectsOpt, check_objects, fail, user_errors, write_report
from swarm.errors import SwarmError
from swarm.rundir import SUMMARY, RunDir

app = typer.Typer(no_args_is_help=True, help="Batch runs over seeds and conditions, with reports.")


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


@app.command("run")
@user_errors
def experiment_run(
    experiment: Annotated[Path, typer.Argument(help="Experiment TOML, e.g. "
                                               "configs/experiments/ctf3-nearest-vs-best.toml.")],
    seeds: Annotated[int | None, typer.Option(help="Use seeds 1..N instead of the file's.")]
    = None,
    jobs: Annotated[int | None, typer.Option(
        min=1, help="Runs at a time (default: number of cores).")] = None,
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
                          f"{RunDir(r.spec.run_dir).up_log}")
    report.build(out_dir)
    _print_report_paths(console, out_dir)
    raise typer.Exit(1 if failed[0] else 0)


@app.command("report")
@user_errors
def experiment_report(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
    archive: Annotated[list[Path] | None, typer.Option(
        help="An earlier report directory of the same experiment (e.g. docs/results/NAME; "
             "repeatable): its finished runs count for the seeds DIRECTORY has not run.")] = None,
    archive_condition: Annotated[list[str] | None, typer.Option(
        help="Take only this condition's runs from the archives (repeatable; default all), e.g. "
             "when code changed what another condition computes.")] = None,
) -> None:
    """(Re)build runs.csv, episodes.csv, summary.json, plots and report.md from saved runs."""
    from rich.console import Console

    from swarm.experiment import report

    if archive_condition and not archive:
        raise fail("--archive-condition needs --archive")
    report.build(directory, archive or (), archive_condition or ())
    _print_report_paths(Console(soft_wrap=True), directory)


@app.command("affordances")
@user_errors
def experiment_affordances(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
    robot: Annotated[str, typer.Option(help="The imitator whose distances are reported.")] = "r1",
    eta: Annotated[list[float] | None,
                   typer.Option(min=0.0, max=1.0,
                                help="Weights of D_struct in D_AN (repeat; default Tab. 9.6's).")] = None,
    objects: ObjectsOpt = "shared",
) -> None:
    """Affordance-network distances of one robot to the others over an experiment's runs, beside
    Tab. 9.6 (§9.7.2), with the rows of every robot's table and the edges of its network: writes
    affordances.md and affordances.csv into DIRECTORY."""
    from swarm.experiment.affordances import ETAS, aggregate, report

    etas = tuple(eta) if eta else ETAS
    check_objects(objects)
    result = aggregate(directory, robot, etas, objects)
    md, csv = report(result, f"# Affordance distances of {robot} ({directory.name})\n")
    write_report(directory, "affordances", md, csv)


@app.command("demonstrators")
@user_errors
def experiment_demonstrators(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
) -> None:
    """Whom the robots of a mixed group imitated (§9): per condition, the share of imported
    episodes from robots built alike and of alike imitatees, beside chance: writes
    demonstrators.md and demonstrators.csv into DIRECTORY."""
    from swarm.experiment.demonstrators import aggregate, report

    md, csv = report(aggregate(directory), f"# Whom the robots imitated ({directory.name})\n")
    write_report(directory, "demonstrators", md, csv)


@app.command("robustness")
@user_errors
def experiment_robustness(
    directory: Annotated[Path, typer.Argument(help="Output directory of `experiment run`.")],
    robot: Annotated[str, typer.Option(help="The imitator.")] = "r1",
    episodes: Annotated[int | None, typer.Option(
        min=1, help="Episodes (trials) per replay (default §9.7.3's 35; with --clustered 70, §9.7.4: "
             "\"over 65 trials\").")] = None,
    repeats: Annotated[int, typer.Option(min=1, help="Replays of each run's table per condition.")] = 10,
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
    check_objects(objects)
    if no_success not in NO_SUCCESS:
        raise fail(f"--no-success: {no_success!r} is not allowed; use {' or '.join(NO_SUCCESS)}")
    runs = sorted(p for p in (directory / "runs").glob("*/seed-*") if RunDir(p).knowledge_dir.is_dir())
    if not runs:
        raise fail(f"{directory}: no finished runs (runs/<condition>/seed-N/knowledge)")
    fractions = tuple(unknown) if unknown else FRACTIONS
    if any(not 0.0 <= f < 1.0 for f in fractions):
        raise fail(f"--unknown must lie in [0, 1), got {fractions}")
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
    for name in ("report.md", SUMMARY, "runs.csv", "episodes.csv", "plots"):
        console.print(f"  {out_dir / name}")


