"""The run directory (README.md, "A run directory"): the name of every file in it, and how its
JSON files are written and read.

As swarm/bus/keys.py is for key expressions, no other module spells a run file's name: the
supervisor, the world and robot processes, the one-process engine, the experiment runner and
the tools ask `RunDir` (tests/test_rundir.py checks it). Writes that must never leave half a
file (summary, processes, the world's snapshot, knowledge checkpoints) go through
`atomic_write_bytes` / `atomic_write_json`; the JSON-lines files (events, statuses, truth) are
appended a record a line (`append_jsonl`) and read back with `read_jsonl`, which keeps what is
whole of a run killed mid-line.

Pure standard library. The learning layers (motivation, strategy, skill, imitation,
affordance) do no file I/O and do not import it.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

CONFIG = "config.toml"
"""The resolved config, seed included (what `swarm replay` runs again)."""
EVENTS = "events.jsonl"
"""Every world and supervisor event, append-only; wall-clock time only in the `wall` field.
Its presence means the directory holds a run."""
STATUS = "status.jsonl"
"""Every robot status received (telemetry: may miss a message under load)."""
TRUTH = "truth.jsonl"
"""The world's ground truth every `world.truth_every` ticks (`swarm replay --gif`, `swarm view`)."""
SUMMARY = "summary.json"
"""What a finished run amounts to (swarm/fleet/summary.py). An experiment directory's own
summary (`swarm experiment report`) has the same name."""
SNAPSHOT = "world_state.json"
"""The world's last state snapshot (`world.snapshot_every`), for a restarted world's resume."""
LATENCY = "latency.json"
"""Control-loop latency percentiles of the run (world/process.py)."""
PROCESSES = "processes.json"
"""The fleet's processes: pid, restarts and argv of each."""
ARENA = "arena.png"
"""The arena at the end, rendered headless."""
LEARNED = "learned.json"
"""What the robots learned (`swarm demo`, as `swarm learned --json` writes it)."""
ANIMATION = "run.gif"
"""The run drawn top-down (`swarm demo`)."""
UP_LOG = "up.log"
"""The output of an experiment run's `swarm up` (swarm/experiment/runner.py)."""
FAILED = "failed.json"
"""Why an experiment run failed (what the report lists and the next `run` retries)."""
LOGS = "logs"
"""Directory: one log per process (`<name>.log`)."""
KNOWLEDGE = "knowledge"
"""Directory: each robot's knowledge checkpoint (`<id>.json`, the one before as `<id>.json.prev`)."""
SECRETS = "secrets"
"""Directory: secure mode's per-process credentials, owner-only (swarm/bus/security.py)."""

FILES = (CONFIG, EVENTS, STATUS, TRUTH, SUMMARY, SNAPSHOT, LATENCY, PROCESSES, ARENA, LEARNED,
         ANIMATION, UP_LOG, FAILED)
"""Every file name of a run directory."""
DIRS = (LOGS, KNOWLEDGE, SECRETS)
"""Every directory of a run directory."""

TMP_SUFFIX = ".tmp"
"""An atomic write's temporary file: `<name>.tmp` beside the file it becomes."""
PREV_SUFFIX = ".prev"
"""The file an atomic write replaced, where it is kept (knowledge checkpoints)."""


class RunDir:
    """The paths of one run directory."""

    __slots__ = ("path",)

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    @property
    def config(self) -> Path:
        return self.path / CONFIG

    @property
    def events(self) -> Path:
        return self.path / EVENTS

    @property
    def status(self) -> Path:
        return self.path / STATUS

    @property
    def truth(self) -> Path:
        return self.path / TRUTH

    @property
    def summary(self) -> Path:
        return self.path / SUMMARY

    @property
    def snapshot(self) -> Path:
        return self.path / SNAPSHOT

    @property
    def latency(self) -> Path:
        return self.path / LATENCY

    @property
    def processes(self) -> Path:
        return self.path / PROCESSES

    @property
    def arena(self) -> Path:
        return self.path / ARENA

    @property
    def learned(self) -> Path:
        return self.path / LEARNED

    @property
    def animation(self) -> Path:
        return self.path / ANIMATION

    @property
    def up_log(self) -> Path:
        return self.path / UP_LOG

    @property
    def failed(self) -> Path:
        return self.path / FAILED

    @property
    def logs(self) -> Path:
        return self.path / LOGS

    @property
    def knowledge_dir(self) -> Path:
        return self.path / KNOWLEDGE

    @property
    def secrets(self) -> Path:
        return self.path / SECRETS

    def log(self, process: str) -> Path:
        """The log of one process ("router", "world", "robot-r1", "supervisor")."""
        return self.logs / f"{process}.log"

    def knowledge(self, robot_id: str) -> Path:
        """A robot's knowledge checkpoint."""
        return self.knowledge_dir / f"{robot_id}.json"

    def checkpoints(self) -> list[Path]:
        """Every robot's knowledge checkpoint, by file name (neither `.prev` nor `.tmp` files)."""
        return sorted(self.knowledge_dir.glob("*.json"))

    def holds_run(self) -> bool:
        """Whether a run was (or is being) recorded here: a new run must not mix with it."""
        return self.events.exists()

    def files(self) -> dict[str, str]:
        """The `files` entry of the summary: where each file of the run is (the arena once drawn)."""
        return {"config": str(self.config), "events": str(self.events), "status": str(self.status),
                "truth": str(self.truth), "summary": str(self.summary),
                **({"arena": str(self.arena)} if self.arena.exists() else {}),
                "logs": str(self.logs)}


def previous(path: Path) -> Path:
    """Where an atomic write with `keep_previous` keeps the file it replaced: `<name>.prev`."""
    return path.with_name(path.name + PREV_SUFFIX)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, keep_previous: bool = False) -> None:
    """Write `data` to `path` so that a reader sees the old file or the new one, never a part:
    a temporary file beside it (`<name>.tmp`), flushed and fsynced, renamed over `path`. With
    `keep_previous` the file it replaces is kept as `<name>.prev` first. OSError when it fails;
    the temporary file is removed then and the old file is where it was."""
    path = Path(path)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if keep_previous and path.exists():
            os.replace(path, previous(path))
        os.replace(tmp, path)
    except OSError:
        if tmp.is_file():  # (not whatever else may stand in its way)
            tmp.unlink(missing_ok=True)
        raise


def atomic_write_json(path: str | os.PathLike[str], data: Any, indent: int | None = None,
                      separators: tuple[str, str] | None = None) -> None:
    """`data` as JSON (json.dumps with `indent` and `separators`), written atomically
    (`atomic_write_bytes`). The encoding comes first: a value JSON has no form for raises
    TypeError before the file is touched."""
    atomic_write_bytes(path, json.dumps(data, indent=indent, separators=separators).encode())


def append_jsonl(fh: IO[str], record: Any, flush: bool = False) -> None:
    """One record, one line, on a JSON-lines file open for appending (`flush`: for a reader
    that follows the file as it grows)."""
    fh.write(json.dumps(record) + "\n")
    if flush:
        fh.flush()


def csv_text(rows: Iterable[Iterable[Any]]) -> str:
    """The text of a CSV file of `rows` (the first one the header), a line each ending in "\n":
    the csv module's quoting, so a field with a comma, a quote or a line break stays one field."""
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    return out.getvalue()


class BadLine(ValueError):
    """A line of a JSON-lines file that is not JSON (`read_jsonl(strict=True)`): "<path>:<n>: ..."."""


def read_jsonl(path: str | os.PathLike[str], strict: bool = False) -> list[Any]:
    """The records of a JSON-lines file (events, statuses, truth); [] if there is none. Blank
    lines are skipped. A line that is not JSON is skipped too (a run killed mid-line leaves a
    partial last line: what is whole is kept), or, with `strict`, raises BadLine saying which
    line (for a reader that must have every record: `swarm replay`, `swarm learned`)."""
    path = Path(path)
    if not path.exists():
        return []
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if strict:
                raise BadLine(f"{path}:{n}: not a JSON line") from None
    return out
