"""What `swarm view` shows, from a recorded run or from a live fleet, as the run files' records.

The page receives the same three kinds of records in both cases, in the line format of the run
directory (`truth.jsonl`, `status.jsonl`, `events.jsonl`; see swarm/fleet/supervisor.py), plus
one `scene`: the arena, the bases with their colours and values, and the robots' ids and sizes.

- `scene(sc)`: the scene of a scenario (a run's config.toml, or the config a live fleet was
  started with; without one the page fits the view to what it sees and draws no bases).
- `Recording(run_dir)`: every record of a finished run, for play, pause and seek in the page.
- `LiveFeed`: subscribes to a fleet's truth, status and events through `swarm.bus.node.Node`
  (zenoh stays behind swarm/bus) and hands each record to a callback, from Zenoh's threads.
  The latest truth, every robot's latest status and the last events are kept for a page that
  connects later.
"""

from __future__ import annotations

import json
import threading
from collections import deque
from collections.abc import Callable
from pathlib import Path

from swarm import config as cfgmod
from swarm.config import Scenario
from swarm.errors import SwarmError

KEEP_EVENTS = 200
"""Events a live feed keeps for pages that connect later."""


def scene(sc: Scenario | None) -> dict:
    """The static part of the picture."""
    if sc is None:
        return {"name": "", "arena": None, "bases": [], "robots": []}
    return {"name": sc.scenario.name,
            "arena": list(sc.world.arena.size),
            "bases": [{"id": b.id, "x": b.position[0], "y": b.position[1], "radius": b.radius,
                       "colour": list(b.colour), "value": b.value} for b in sc.world.bases],
            "robots": [{"id": r.id, "radius": max(r.morphology.chassis[:2]) / 2,
                        "controller": r.controller} for r in sc.robots]}


def _jsonl(path: Path) -> list[dict]:
    out = []
    if not path.is_file():
        return out
    with path.open() as f:
        for n, line in enumerate(f, 1):
            if line.strip():
                try:
                    out.append(json.loads(line))
                except json.JSONDecodeError:
                    raise SwarmError(f"{path}:{n}: not a JSON line") from None
    return out


class Recording:
    """A finished (or still growing) run directory, read whole."""

    def __init__(self, run_dir: Path):
        self.run_dir = Path(run_dir)
        cfg = self.run_dir / "config.toml"
        if not cfg.is_file():
            raise SwarmError(f"{run_dir}: no config.toml; give the run directory of a `swarm up`")
        if not (self.run_dir / "truth.jsonl").is_file():
            raise SwarmError(f"{run_dir}: no truth.jsonl; nothing to show")
        self.scenario = cfgmod.load(cfg)

    def scene(self) -> dict:
        return {**scene(self.scenario), "mode": "recording"}

    def records(self) -> dict:
        """Every truth, status and event record, as the files hold them (wall fields dropped)."""
        rd = self.run_dir
        events = [{k: v for k, v in e.items() if k != "wall"} for e in _jsonl(rd / "events.jsonl")]
        return {"truth": _jsonl(rd / "truth.jsonl"), "status": _jsonl(rd / "status.jsonl"),
                "events": events}


class LiveFeed:
    """A live fleet's truth, status and events, as records, to `on_record(kind, record)`."""

    def __init__(self, connect: str, fleet: str, sc: Scenario | None = None,
                 zenoh_config: str | None = None, connect_timeout: float = 5.0):
        from swarm.bus.session import SessionSpec

        self.spec = SessionSpec(mode="client", connect=(connect,), connect_timeout=connect_timeout,
                                config_file=zenoh_config)
        self.fleet = fleet
        self.scenario = sc
        self.truth: dict | None = None
        self.status: dict[str, dict] = {}
        self.events: deque[dict] = deque(maxlen=KEEP_EVENTS)
        self.on_record: Callable[[str, dict], None] | None = None
        self._lock = threading.Lock()
        self._node = None

    def scene(self) -> dict:
        return {**scene(self.scenario), "mode": "live", "fleet": self.fleet}

    def snapshot(self) -> list[tuple[str, dict]]:
        """What a page that connects now gets first: the last truth, statuses and events."""
        with self._lock:
            out = [("status", s) for _, s in sorted(self.status.items())]
            out += [("event", e) for e in self.events]
            if self.truth is not None:
                out.append(("truth", self.truth))
        return out

    def start(self) -> None:
        from swarm.bus.node import Node
        from swarm.fleet.supervisor import status_record, truth_record
        from swarm.protocol import RobotStatus, Truth, WorldEvent

        self._node = node = Node(self.spec, self.fleet)
        k = node.keys

        def on_truth(_key: str, tr: Truth) -> None:
            rec = truth_record(tr)
            with self._lock:
                self.truth = rec
            self._emit("truth", rec)

        def on_status(_key: str, st: RobotStatus) -> None:
            rec = status_record(st)
            with self._lock:
                self.status[st.id] = rec
            self._emit("status", rec)

        def on_event(_key: str, ev: WorldEvent) -> None:
            rec = {"kind": ev.kind, "tick": ev.tick, "t": ev.t, "robot": ev.robot,
                   "object": ev.object, "base": ev.base, "detail": dict(ev.detail)}
            with self._lock:
                self.events.append(rec)
            self._emit("event", rec)

        node.subscribe(k.truth(), Truth, on_truth)
        node.subscribe(k.all_status(), RobotStatus, on_status)
        node.subscribe(k.events(), WorldEvent, on_event)

    def _emit(self, kind: str, rec: dict) -> None:
        cb = self.on_record
        if cb is not None:
            cb(kind, rec)

    def close(self) -> None:
        if self._node is not None:
            self._node.close()
            self._node = None
