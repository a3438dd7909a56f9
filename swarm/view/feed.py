"""What `swarm view` shows, from a recorded run or from a live fleet, as the run files' records.

The page receives the same three kinds of records in both cases, in the line format of the run
directory (`truth.jsonl`, `status.jsonl`, `events.jsonl`; see swarm/fleet/recorder.py), plus
one `scene`: the arena, the bases with their colours and values, and the robots' ids and sizes.

- `scene(sc)`: the scene of a scenario (a run's config.toml, or the config a live fleet was
  started with; without one the page fits the view to what it sees and draws no bases).
- `Recording(run_dir)`: every record of a finished run, for play, pause and seek in the page.
- `LiveFeed`: subscribes to a fleet's truth, status and events through `swarm.bus.node.Node`
  (zenoh stays behind swarm/bus) and hands each record to a callback, from Zenoh's threads.
- `RunDirFeed`: follows a run directory as it is written (`swarm view RUN_DIR --follow`, and
  `swarm demo`, whose one-process run has no bus), from a thread.
Both keep the latest truth, every robot's latest status and the last events for a page that
connects later.
"""

from __future__ import annotations

import contextlib
import json
import threading
from collections import deque
from collections.abc import Callable
from pathlib import Path

from swarm import config as cfgmod
from swarm.config import Scenario
from swarm.errors import SwarmError
from swarm.rundir import EVENTS, STATUS, TRUTH, RunDir, read_jsonl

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


def recognitions(run_dir: Path) -> dict[str, dict]:
    """Each imitating robot's last recognition (`swarm imitation`'s timeline: demonstrator,
    span, best-voted skill per stretch) from the run's knowledge checkpoints; {} without any."""
    from swarm.experiment.recognition import logs

    try:
        found = logs(run_dir)
    except SwarmError:
        return {}
    return {rid: {k: entries[-1].get(k) for k in ("demonstrator", "t_start", "t_end", "timeline",
                                                    "imported")}
            for rid, entries in found.items() if entries}


class Recording:
    """A finished (or still growing) run directory, read whole."""

    def __init__(self, run_dir: Path):
        self.run_dir = Path(run_dir)
        rd = RunDir(run_dir)
        if not rd.config.is_file():
            raise SwarmError(f"{run_dir}: no {rd.config.name}; give the run directory of a `swarm up`")
        if not rd.truth.is_file():
            raise SwarmError(f"{run_dir}: no {rd.truth.name}; nothing to show")
        self.scenario = cfgmod.load(rd.config)

    def scene(self) -> dict:
        return {**scene(self.scenario), "mode": "recording"}

    def recognitions(self) -> dict[str, dict]:
        return recognitions(self.run_dir)

    def records(self) -> dict:
        """Every truth, status and event record, as the files hold them (wall fields dropped)."""
        rd = RunDir(self.run_dir)
        events = [{k: v for k, v in e.items() if k != "wall"} for e in read_jsonl(rd.events)]
        return {"truth": read_jsonl(rd.truth), "status": read_jsonl(rd.status), "events": events}


class _Feed:
    """Records as they come, to `on_record(kind, record)`; the latest kept for late pages."""

    def __init__(self, sc: Scenario | None) -> None:
        self.scenario = sc
        self.truth: dict | None = None
        self.status: dict[str, dict] = {}
        self.events: deque[dict] = deque(maxlen=KEEP_EVENTS)
        self.on_record: Callable[[str, dict], None] | None = None
        self._lock = threading.Lock()

    def snapshot(self) -> list[tuple[str, dict]]:
        """What a page that connects now gets first: the last truth, statuses and events."""
        with self._lock:
            out = [("status", s) for _, s in sorted(self.status.items())]
            out += [("event", e) for e in self.events]
            if self.truth is not None:
                out.append(("truth", self.truth))
        return out

    def _record(self, kind: str, rec: dict) -> None:
        with self._lock:
            if kind == "truth":
                self.truth = rec
            elif kind == "status":
                self.status[rec["id"]] = rec
            else:
                self.events.append(rec)
        cb = self.on_record
        if cb is not None:
            cb(kind, rec)


class RunDirFeed(_Feed):
    """A run directory being written (by `swarm up` of either engine): its new lines, live."""

    FILES = (("truth", TRUTH), ("status", STATUS), ("event", EVENTS))

    def __init__(self, run_dir: Path, poll: float = 0.1):
        self.run_dir = Path(run_dir)
        cfg = RunDir(run_dir).config
        super().__init__(cfgmod.load(cfg) if cfg.is_file() else None)
        self.poll = poll
        self._offsets: dict[str, int] = {}
        self._rest: dict[str, str] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def scene(self) -> dict:
        return {**scene(self.scenario), "mode": "live", "fleet": str(self.run_dir)}

    def recognitions(self) -> dict[str, dict]:
        return recognitions(self.run_dir)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._follow, name="view-follow", daemon=True)
        self._thread.start()

    def _follow(self) -> None:
        while not self._stop.is_set():
            self.poll_once()
            self._stop.wait(self.poll)

    def poll_once(self) -> int:
        """Read what was appended to the three files since the last call; a line not yet
        finished waits for its end. Returns how many records it handed on."""
        n = 0
        for kind, name in self.FILES:
            path = self.run_dir / name
            if not path.is_file():
                continue
            with path.open() as f:
                f.seek(self._offsets.get(name, 0))
                chunk = f.read()
                self._offsets[name] = f.tell()
            lines = (self._rest.get(name, "") + chunk).split("\n")
            self._rest[name] = lines.pop()
            for line in lines:
                if line.strip():
                    with contextlib.suppress(json.JSONDecodeError):
                        rec = json.loads(line)
                        rec.pop("wall", None)
                        self._record(kind, rec)
                        n += 1
        return n

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)


class LiveFeed(_Feed):
    """A live fleet's truth, status and events, from the bus, as records."""

    def __init__(self, connect: str, fleet: str, sc: Scenario | None = None,
                 zenoh_config: str | None = None, connect_timeout: float = 5.0):
        from swarm.bus.session import client_spec

        super().__init__(sc)
        self.spec = client_spec(connect, connect_timeout=connect_timeout, config_file=zenoh_config)
        self.fleet = fleet
        self._node = None
        self._recognitions: dict[str, dict] = {}

    def scene(self) -> dict:
        return {**scene(self.scenario), "mode": "live", "fleet": self.fleet}

    def recognitions(self) -> dict[str, dict]:
        """Each imitating robot's newest recognition, as its process published it."""
        with self._lock:
            return dict(self._recognitions)

    def start(self) -> None:
        from swarm.bus.node import Node
        from swarm.fleet.recorder import status_record, truth_record
        from swarm.protocol import Recognition, RobotStatus, Truth, WorldEvent

        if self._node is not None:
            return  # already open (the CLI opens it first, so that a bad --connect is one line)
        self._node = node = Node(self.spec, self.fleet)
        k = node.keys

        node.subscribe(k.truth(), Truth, lambda _k, tr: self._record("truth", truth_record(tr)))
        node.subscribe(k.all_status(), RobotStatus,
                       lambda _k, st: self._record("status", status_record(st)))
        def event(_k: str, ev: WorldEvent) -> None:
            self._record("event", {"kind": ev.kind, "tick": ev.tick, "t": ev.t, "robot": ev.robot,
                                   "object": ev.object, "base": ev.base, "detail": dict(ev.detail)})

        def recognition(key: str, r: Recognition) -> None:
            rid = k.robot_of(key)  # the key says whose it is (the ACL guards keys, not payloads)
            if rid is None:
                return
            with self._lock:
                self._recognitions[rid] = {
                    "demonstrator": r.demonstrator, "t_start": r.t_start, "t_end": r.t_end,
                    "timeline": [[a, b, lab or None] for a, b, lab in r.timeline],
                    "imported": r.imported}

        node.subscribe(k.events(), WorldEvent, event)
        node.subscribe(k.supervisor_events(), WorldEvent, event)  # restarts, hung robots
        node.subscribe(k.all_recognitions(), Recognition, recognition)

    def close(self) -> None:
        if self._node is not None:
            self._node.close()
            self._node = None
