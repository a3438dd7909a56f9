"""The files `swarm up` records in its run directory (swarm/fleet/supervisor.py): the resolved
config, every event, status and truth as JSON lines, the processes and the summary. Their names
and how they are written are swarm/rundir.py's; this module says what goes into them.

A `Recorder` is not thread-safe: the supervisor calls it under its lock (the bus handlers run
on other threads). The one-process engine (swarm/fleet/inproc.py) and the live view
(swarm/view/feed.py) write the same lines (`event_record`, `status_record`, `truth_record`).
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, TYPE_CHECKING

from swarm import config as cfgmod
from swarm.config import Scenario
from swarm.protocol import RobotStatus, Truth, WorldEvent
from swarm.rundir import RunDir, append_jsonl, atomic_write_json

if TYPE_CHECKING:
    from swarm.fleet.spawn import Child


def event_record(ev: WorldEvent) -> dict:
    """The events.jsonl line of an event (wall clock in its own field, `wall`)."""
    return {"kind": ev.kind, "tick": ev.tick, "t": round(ev.t, 6), "robot": ev.robot,
            "object": ev.object, "base": ev.base, "detail": ev.detail, "wall": ev.wall}


def truth_record(tr: Truth) -> dict:
    """The truth.jsonl line of a ground-truth message (for `swarm replay --gif`)."""
    return {"tick": tr.tick, "t": round(tr.t, 6),
            "robots": [[r.id, round(r.x, 4), round(r.y, 4), round(r.yaw, 4), r.led] for r in tr.robots],
            "objects": [[o.id, round(o.x, 4), round(o.y, 4), round(o.z, 4)] for o in tr.objects]}


def status_record(st: RobotStatus) -> dict:
    """The status.jsonl line of a robot status (telemetry: may miss a message under load)."""
    return {"id": st.id, "tick": st.tick, "t": round(st.t, 6), "controller": st.controller,
            "state": st.state, "deliveries": st.deliveries, "led": st.led,
            "dropped": st.dropped, "restarts": st.restarts, "extra": st.extra}


def write_config(paths: RunDir, scenario: Scenario, seed: int) -> Path:
    """The resolved config, seed included (what `swarm replay` runs again); its path."""
    resolved = cfgmod.merge(cfgmod.to_dict(scenario), {"scenario": {"seed": seed}})
    paths.config.write_text(cfgmod.dumps_toml(resolved))
    return paths.config


class Recorder:
    """The run directory's files of one fleet run, written as the run goes."""

    def __init__(self, run_dir: Path) -> None:
        self.paths = RunDir(run_dir)
        self._events: IO[str] | None = None
        self._status: IO[str] | None = None
        self._truth: IO[str] | None = None

    def make_dirs(self) -> None:
        """The run directory and its logs directory (before anything is started)."""
        self.paths.logs.mkdir(parents=True, exist_ok=True)

    def log(self, process: str) -> Path:
        return self.paths.log(process)

    def open(self, scenario: Scenario, seed: int) -> Path:
        """Write the resolved config and open the JSON-lines files for appending; the config's path."""
        path = write_config(self.paths, scenario, seed)
        self._events = open(self.paths.events, "a")  # noqa: SIM115 (close())
        self._status = open(self.paths.status, "a")  # noqa: SIM115
        self._truth = open(self.paths.truth, "a")  # noqa: SIM115
        return path

    def event(self, ev: WorldEvent) -> None:
        """A world or supervisor event, flushed: a reader sees each event as it happens."""
        append_jsonl(self._events, event_record(ev), flush=True)

    def status(self, st: RobotStatus) -> None:
        """A robot status (flushed with the next truth)."""
        append_jsonl(self._status, status_record(st))

    def truth(self, tr: Truth) -> None:
        """The world's truth, flushed with the statuses: followed live by `swarm view RUN_DIR --follow`."""
        append_jsonl(self._truth, truth_record(tr), flush=True)
        self._status.flush()

    def processes(self, children: list[Child]) -> None:
        """processes.json: pid, restarts and argv of every child, now."""
        data = {c.name: {"pid": c.pid, "restarts": c.restarts, "argv": c.argv} for c in children}
        atomic_write_json(self.paths.processes, data, indent=1)

    def summary(self, summary: dict) -> None:
        atomic_write_json(self.paths.summary, summary, indent=2)

    def close(self) -> None:
        """Close the JSON-lines files (after the bus is closed: no handler writes any more)."""
        for f in (self._events, self._status, self._truth):
            if f is not None:
                f.close()
