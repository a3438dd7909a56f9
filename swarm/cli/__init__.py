"""`swarm`: start, supervise and inspect fleets; run single processes across machines; benchmark.

Each command's docstring is its --help. User errors (bad config, port in use, router unreachable,
unknown robot id, a value out of an option's range) print one line and exit with code 2.

One module per group of commands: `fleet` (running, watching and replaying fleets), `process`
(a fleet's single processes, to run it across machines, and `status`), `experiment` (batch runs
and their reports, `learned`), `inspection` (what the robots of a run recognised, found out and
decided), `bench`; `common` holds what they share.
"""

from __future__ import annotations

import typer

from swarm.cli import bench, experiment, fleet, inspection, process
from swarm.cli.common import OneLineRangeErrors

__all__ = ["app", "main"]

app = typer.Typer(cls=OneLineRangeErrors, add_completion=False, no_args_is_help=True,
                  help="Robot swarm that learns and imitates (thesis: Learning and imitation "
                       "in heterogeneous robot groups).")
app.add_typer(bench.app, name="bench")
app.add_typer(experiment.app, name="experiment")
# in the order `swarm --help` lists them
for command in (fleet.up, experiment.learned, fleet.demo, fleet.view, fleet.replay,
                inspection.debug, process.router, process.world, process.robot, process.status,
                inspection.affordances, inspection.imitation):
    app.command()(command)


def main() -> None:
    """Console-script entry point."""
    app(prog_name="swarm")
