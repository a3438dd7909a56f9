"""A lockstep run in one process: the world's `Simulation` and every robot's `Robot` core, with
no bus in between.

It follows the world process' lockstep loop tick for tick: perceptions of tick k to every
robot, each robot's command for k applied, one control period stepped, so a run here is the
fleet's run with the same seed, and a tool can stop at any tick and look inside any robot
(`swarm debug`). With `roundtrip` (the default, as issue 18 asks: what a robot sees is bit for
bit what it would receive over Zenoh) every perception and command goes through the wire codec;
the codec is lossless, so without it the run is the same (tested in
tests/integration/test_inproc.py: event for event and in every robot's knowledge), about 10 %
faster: the PettingZoo env (`swarm.env`) hands them over as they are.

With a `run_dir` it is `swarm up --engine inproc`: it writes what a fleet's run directory holds
for the same seed — `config.toml`, `events.jsonl` (the world's events with the `start` and `end`
records; only the `wall` fields differ), `status.jsonl` (each robot's status on its grid),
`truth.jsonl`, `knowledge/<id>.json` (each robot's checkpoint on its grid and at the end),
`arena.png` and `summary.json` — tested against `swarm up` (tests/integration/test_inproc.py).
What it leaves out is what only processes have: liveliness, restarts, deadlines, the
world's snapshot for a resume, the bus' latency figures.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from swarm import config as cfgmod
from swarm.bus import codec
from swarm.config import Scenario
from swarm.protocol import Command, Perception, RobotStatus, WorldEvent
from swarm.robot import checkpoint
from swarm.robot.core import Robot
from swarm.rundir import RunDir, append_jsonl, atomic_write_json
from swarm.seeding import world_rng

_NONE = Command(tick=-1)
"""No command yet (not done)."""

ENGINES = ("fleet", "inproc")
"""How a run is executed: a real fleet of processes on a bus, or this module in one process."""


@dataclass
class InprocRun:
    """What a run produced: the robots (to look into), the world's events, the end time."""

    robots: dict[str, Robot]
    events: list[WorldEvent] = field(default_factory=list)
    ticks: int = 0
    sim_seconds: float = 0.0
    sim: object = None
    """The world's `Simulation` while the run lasts (closed afterwards)."""
    commands: dict[str, Command] = field(default_factory=dict)
    """Each robot's command of the last tick."""
    interrupted: bool = False
    """The run was stopped before its stop rule."""

    def deliveries(self) -> list[WorldEvent]:
        return [e for e in self.events if e.kind == "delivered"]


class _Files:
    """The run directory's files, written as a fleet's supervisor and processes write them."""

    def __init__(self, run_dir: Path, scenario: Scenario, seed: int) -> None:
        from swarm.fleet.recorder import event_record, status_record, truth_record

        self.dir = run_dir
        self.paths = paths = RunDir(run_dir)
        self.event_record, self.status_record, self.truth_record = (
            event_record, status_record, truth_record)
        run_dir.mkdir(parents=True, exist_ok=True)
        paths.logs.mkdir(exist_ok=True)
        resolved = cfgmod.merge(cfgmod.to_dict(scenario), {"scenario": {"seed": seed}})
        paths.config.write_text(cfgmod.dumps_toml(resolved))
        self.events: IO[str] = open(paths.events, "a")  # noqa: SIM115 (close())
        self.status: IO[str] = open(paths.status, "a")  # noqa: SIM115
        self.truth: IO[str] = open(paths.truth, "a")  # noqa: SIM115

    def event(self, ev: WorldEvent) -> None:
        # flushed as the supervisor does: a reader sees each event as it happens
        append_jsonl(self.events, self.event_record(WorldEvent(
            ev.kind, ev.tick, ev.t, ev.robot, ev.object, ev.base, time.time(), ev.detail)), flush=True)

    def robot_status(self, st: RobotStatus) -> None:
        append_jsonl(self.status, self.status_record(st))

    def close(self) -> None:
        for f in (self.events, self.status, self.truth):
            f.close()


class Lockstep:
    """The lockstep loop of the world process, in this process, a tick at a time: the world's
    `Simulation` and a `Robot` core for every robot not in `external` (whose commands the caller
    gives: `swarm.env`). One tick: `perceive()`, a command per robot (`Robot.step` or the
    caller's) to `apply`, then `advance()`. `run` below and the PettingZoo env drive it."""

    def __init__(self, scenario: Scenario, seed: int, roundtrip: bool = True,
                 external: frozenset[str] | set[str] = frozenset()) -> None:
        from world.sim import Simulation  # pybullet only behind world/

        unknown = sorted(set(external) - set(scenario.robot_ids))
        if unknown:
            raise ValueError(f"no robot {unknown[0]!r} in the scenario")
        self.scenario = scenario
        self.roundtrip = roundtrip
        self.sim = Simulation(scenario, world_rng(seed, len(scenario.robots)))
        self.robots = {rid: Robot(scenario, rid, seed) for rid in self.sim.robot_ids
                       if rid not in external}
        self.delivered = dict.fromkeys(self.sim.robot_ids, 0)
        """Deliveries per robot, from the world's events (the world process' stop rule)."""

    def perceive(self) -> dict[str, Perception]:
        """Every robot's perception of the current tick."""
        percs = self.sim.perceptions()
        if self.roundtrip:
            percs = {rid: codec.decode(codec.encode(p), Perception) for rid, p in percs.items()}
        return percs

    def apply(self, robot_id: str, cmd: Command) -> Command:
        """Hand a robot's command to the world (through the codec with `roundtrip`)."""
        if self.roundtrip:
            cmd = codec.decode(codec.encode(cmd), Command)
        self.sim.apply(robot_id, cmd)
        return cmd

    def advance(self) -> list[WorldEvent]:
        """Step the world one control period; its events (deliveries counted)."""
        events = self.sim.step()
        for ev in events:
            if ev.kind == "delivered" and ev.robot in self.delivered:
                self.delivered[ev.robot] += 1
        return events

    def close(self) -> None:
        self.sim.close()


def run(scenario: Scenario, seed: int, sim_seconds: float | None = None,
        episodes: int | None = None, roundtrip: bool = True, until_explored: bool = False,
        on_tick: Callable[[InprocRun, dict[str, Perception]], bool | None] | None = None,
        on_start: Callable[[Robot], None] | None = None,
        run_dir: Path | None = None, stop: threading.Event | None = None) -> InprocRun:
    """Run until `sim_seconds`, until every robot has `episodes` deliveries or, with
    `until_explored`, until every robot's last command says `done` (the world process' stop
    rules, world/process.py); `on_start(robot)` for each robot before the first tick,
    `on_tick(run, perceptions)` after each robot has answered (True stops). With `run_dir`,
    write the run's files there (see the module's docstring). `stop` set (by a signal handler)
    ends the run after the current tick; its summary then says interrupted."""
    if sim_seconds is None and episodes is None and not until_explored:
        raise ValueError("give sim_seconds, episodes or until_explored")
    out = InprocRun(robots={})
    files = _Files(Path(run_dir), scenario, seed) if run_dir is not None else None
    ckpt = {rid: files.paths.knowledge(rid) for rid in scenario.robot_ids} if files else {}
    truth_every = scenario.world.truth_every
    wall0 = time.monotonic()
    loop: Lockstep | None = None
    explored = False
    try:
        loop = Lockstep(scenario, seed, roundtrip)
        sim, delivered = loop.sim, loop.delivered
        out.robots = loop.robots
        out.sim = sim
        for robot in out.robots.values():
            if on_start is not None:
                on_start(robot)
        if files:
            files.event(WorldEvent("start", 0, 0.0, detail={"robots": float(len(sim.robot_ids))}))
        while True:
            if stop is not None and stop.is_set():
                out.interrupted = True
                break
            if sim_seconds is not None and sim.t >= sim_seconds - 1e-9:
                break
            if episodes is not None and all(n >= episodes for n in delivered.values()):
                break
            if until_explored:
                explored = all(out.commands.get(r, _NONE).done for r in sim.robot_ids)
                if explored:
                    break
            percs = loop.perceive()
            for rid, p in percs.items():
                robot = out.robots[rid]
                step = robot.step(p)
                if files:
                    if step.checkpoint:
                        checkpoint.save_knowledge(robot, ckpt[rid])
                    if step.status is not None:
                        files.robot_status(step.status)
                out.commands[rid] = loop.apply(rid, step.command)
            for ev in loop.advance():
                out.events.append(ev)
                if files:
                    files.event(ev)
            if files and sim.tick % truth_every == 0:
                # flushed: followed live by `swarm view RUN_DIR --follow`, `swarm demo`
                append_jsonl(files.truth, files.truth_record(sim.truth()), flush=True)
                files.status.flush()
            out.ticks, out.sim_seconds = sim.tick, sim.t
            if on_tick is not None and on_tick(out, percs):
                break
        if files:
            for rid, robot in out.robots.items():
                checkpoint.save_knowledge(robot, ckpt[rid])
            try:
                sim.render_png(files.paths.arena)
            except Exception:  # noqa: BLE001 (a picture must not fail the run)
                pass
            counters = {"ticks": float(sim.tick), "sim_seconds": sim.t, "late": 0.0,
                        "dropped": 0.0, "unknown_cmds": 0.0, "duplicate_cmds": 0.0,
                        "future_cmds": 0.0,
                        "deliveries": float(sum(delivered.values())),
                        **({"explored": float(explored)} if until_explored else {})}
            if not out.interrupted:  # as the fleet: no `end` when it was stopped
                end = WorldEvent("end", sim.tick, sim.t, detail=counters)
                files.event(end)
                out.events.append(end)
            _write_summary(files.dir, scenario, seed, out, time.monotonic() - wall0)
    finally:
        if loop is not None:
            loop.close()
        if files:
            files.close()
    return out


def _write_summary(rd: Path, scenario: Scenario, seed: int, out: InprocRun, wall: float) -> None:
    """summary.json with the fields a fleet's has (swarm/fleet/summary.py); the process-only
    ones are empty."""
    per_base = {b.id: 0 for b in scenario.world.bases}
    ids = list(out.robots)
    per_robot = dict.fromkeys(ids, 0)
    for e in out.deliveries():  # the world's events, as the fleet's supervisor counts them
        per_base[e.base] = per_base.get(e.base, 0) + 1
        if e.robot in per_robot:
            per_robot[e.robot] += 1
    summary = {
        "scenario": scenario.scenario.name, "seed": seed, "clock": scenario.world.clock,
        "engine": "inproc", "completed": not out.interrupted, "interrupted": out.interrupted,
        "failures": [],
        "ticks": int(out.ticks), "sim_seconds": round(out.sim_seconds, 6),
        "wall_seconds": round(wall, 3),
        "rtf": round(out.sim_seconds / wall, 3) if wall > 0 else 0.0,
        "deliveries": {"total": sum(per_base.values()),
                       "per_robot": per_robot,
                       "per_base": per_base},
        "late_commands": {"total": 0, "per_robot": dict.fromkeys(ids, 0)},
        "dropped_messages": {"world": 0, "unknown_robot_cmds": 0, "future_tick_cmds": 0,
                             "duplicate_cmds": 0, "robots": dict.fromkeys(ids, 0)},
        "restarts": dict.fromkeys(ids, 0), "router_restarts": 0, "hangs": dict.fromkeys(ids, 0),
        "latency_ms": {}, "world_restarts": 0, "exit_codes": {}, "router": None,
        "files": RunDir(rd).files(),
    }
    atomic_write_json(RunDir(rd).summary, summary, indent=2)
