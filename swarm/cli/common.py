"""What every group of `swarm` commands shares: options, one-line user errors, loading a scenario
and printing rows as a table (or JSON)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperGroup

from swarm import config as cfgmod
from swarm.errors import SwarmError

ConfigArg = Annotated[Path, typer.Argument(help="Scenario TOML file, e.g. configs/ctf3.toml.")]
ConnectOpt = Annotated[list[str] | None, typer.Option(
    "--connect", help="Router endpoint to connect to, e.g. tcp/192.168.1.10:7447.")]
ListenOpt = Annotated[list[str] | None, typer.Option(
    "--listen", help="Endpoint to listen on, e.g. tcp/0.0.0.0:7447.")]
SeedOpt = Annotated[int | None, typer.Option("--seed", min=0,
                                             help="Root seed (default: the config's).")]
ZenohCfgOpt = Annotated[Path | None, typer.Option(
    "--zenoh-config", help="Standard Zenoh json5 config file, applied first.")]
ConnectTimeoutOpt = Annotated[float, typer.Option(
    "--connect-timeout", help="Seconds to keep trying to reach the router.")]
ObjectsOpt = Annotated[str, typer.Option(
    help="Rows a compared pair's networks are learned on: shared (the objects both robots were seen "
         "exploring) or own (all of each robot's rows); swarm/affordance/distance.py, Eq. 9.29.")]


def fail(msg: str, code: int = 2) -> typer.Exit:
    """Print `error: msg` on stderr; the Exit to raise."""
    typer.echo(f"error: {msg}", err=True)
    return typer.Exit(code)


def user_errors(fn):
    """Turn SwarmError into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except SwarmError as e:
            raise fail(str(e)) from None

    return wrapper


_RANGE_ERRORS = ("greater_than_equal", "less_than_equal")


def out_of_range(e: typer.BadParameter) -> str | None:
    """The one-line message for a value outside an option's `min`/`max`, None for other errors.

    Typer checks the range with pydantic; the value given is in the validation error it chains."""
    param = e.param
    lo, hi = getattr(param, "min", None), getattr(param, "max", None)
    errors = e.__cause__.errors() if hasattr(e.__cause__, "errors") else []
    if (lo is None and hi is None) or not errors or errors[0].get("type") not in _RANGE_ERRORS:
        return None
    allowed = (f"a value >= {lo}" if hi is None else f"a value <= {hi}" if lo is None
               else f"a value in [{lo}, {hi}]")
    return f"{param.opts[0]}: {errors[0]['input']} is out of range; use {allowed}"


class OneLineRangeErrors(TyperGroup):
    """The `swarm` group: a value outside an option's min/max is one `error:` line and exit code
    2, as every other user error (typer would draw its usage panel)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except typer.BadParameter as e:
            msg = out_of_range(e)
            if msg is None:
                raise
            raise fail(msg) from None


def load_scenario(path: Path, seed: int | None, realtime: bool = False) -> cfgmod.Scenario:
    """The scenario at `path`, with --seed and --realtime applied."""
    over: dict = {}
    if seed is not None:
        over["scenario"] = {"seed": seed}
    if realtime:
        over["world"] = {"clock": "realtime"}
    return cfgmod.load(path, over)


def check_objects(objects: str) -> None:
    """--objects names one of the readings of swarm/affordance/distance.py."""
    from swarm.affordance.distance import READINGS

    if objects not in READINGS:
        raise fail(f"--objects: {objects!r} is not allowed; use {' or '.join(READINGS)}")


Cell = str | Callable[[dict], str]
"""A table cell: a format string filled from the row (`"{rtf:.2f}x"`) or a function of the row."""


def print_rows(rows: list[dict], columns: Sequence[tuple[str, Cell]], *, title: str | None = None,
               json_file: Path | None = None, data: object = None, indent: int = 2,
               justify: str = "right", console=None) -> None:
    """Print `rows` as a rich table, one column per (header, cell), and write `data` (default:
    the rows) to `json_file` as JSON when one is given."""
    import json

    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    for header, _ in columns:
        table.add_column(header, justify=justify)
    for row in rows:
        table.add_row(*(cell.format_map(row) if isinstance(cell, str) else cell(row)
                        for _, cell in columns))
    (console or Console()).print(table)
    if json_file:
        json_file.write_text(json.dumps(rows if data is None else data, indent=indent))


def write_report(directory: Path, stem: str, md: str, csv: str) -> None:
    """Write DIRECTORY/STEM.md and STEM.csv, print the markdown and what was written."""
    from rich.console import Console

    (directory / f"{stem}.md").write_text(md)
    (directory / f"{stem}.csv").write_text(csv)
    console = Console(soft_wrap=True)
    console.print(md)
    console.print(f"wrote:\n  {directory / f'{stem}.md'}\n  {directory / f'{stem}.csv'}")
