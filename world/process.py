"""The world process: runs the `Simulation` on the bus under the lockstep or realtime clock
(`LockstepClock`, `RealtimeClock`: what differs between the two, so that the loop does not branch).

Lockstep (DESIGN.md, "Time"): publish `Perception(k)` to every live robot, wait for each one's
`Command(k)` until `lockstep_deadline` (a robot that misses it keeps its last command and a `late`
event is recorded), advance one control period, go to k + 1. Realtime: publish `Perception(k)`,
wait until the wall clock reaches the end of period k, apply the latest command of each robot
(normally its answer to k), step, go to k + 1; the world is idle while the robots answer, so
their commands are received as they come (measured: `swarm bench soak`). The world waits at
start until every configured robot is alive; a robot whose liveliness token disappears is frozen
until it comes back. Commands for ids not in the scenario are ignored and counted. Zenoh
callbacks only record what arrived; PyBullet is touched from the main thread alone.

Stop rules: `sim_seconds`, `episodes` (every robot has delivered that many objects, from the
world's own events) and `until_explored` (every robot's latest command says `done`: each explorer
has tried every object it can reach, swarm/robot/explorer.py; in lockstep the commands of the
tick just stepped, so the run ends on the same tick every time). The `end` event's `explored` is
1 when that rule ended the run.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from pathlib import Path

import numpy as np

from swarm.bus import codec
from swarm.bus.node import Node
from swarm.config import Scenario
from swarm.errors import StartupError
from swarm.protocol import Command, WorldEvent
from swarm.rundir import RunDir, atomic_write_json
from swarm.seeding import world_rng

log = logging.getLogger(__name__)

LATENCY_TICKS = 50
"""Commands for perceptions older than this many ticks count in no latency."""


class LatencyHistogram:
    """Latencies in constant memory: counts in log-spaced bins, 200 per decade from 1 us to
    100 s, with the exact count and maximum. A percentile is the geometric middle of the bin
    holding that rank, within 0.6 % of the exact value. (An array of every latency grew the
    world by 2.9 MB an hour with 10 robots: 3 % in the hour-long soak.)"""

    PER_DECADE = 200
    LOG10_LO = -6.0
    DECADES = 8

    def __init__(self) -> None:
        self.counts = np.zeros(self.PER_DECADE * self.DECADES, dtype=np.int64)
        self.n = 0
        self.max = 0.0

    def add(self, seconds: float) -> None:
        i = int((math.log10(max(seconds, 1e-12)) - self.LOG10_LO) * self.PER_DECADE)
        self.counts[min(max(i, 0), len(self.counts) - 1)] += 1
        self.n += 1
        self.max = max(self.max, seconds)

    def percentile(self, q: float) -> float:
        """The q-th percentile (0-100) by nearest rank, in seconds; nan if empty."""
        if self.n == 0:
            return math.nan
        rank = max(1, math.ceil(q / 100.0 * self.n))
        if rank >= self.n:
            return self.max
        i = int(np.searchsorted(np.cumsum(self.counts), rank))
        return min(10.0 ** (self.LOG10_LO + (i + 0.5) / self.PER_DECADE), self.max)


def latency_counters(latency: LatencyHistogram, applied: int = 0, stale: int = 0
                     ) -> dict[str, float]:
    """Percentiles of the control-loop latency (perception published -> command received), ms.

    The command is applied at the next tick after it arrived (lockstep: at once when the last
    robot's is in; realtime: at the next period boundary), so this is the robots' and the bus'
    share of the loop; the wait for the period boundary is the clock's, not measured here.
    Realtime also counts the commands applied (`applied`) and those among them that answered
    an older perception than the current one (`stale`: the robot's answer was not in by the
    period's end)."""
    out = {"applied_commands": float(applied), "stale_commands": float(stale)}
    if not latency.n:
        return {"latency_n": 0.0, **out}
    p50, p90, p99 = (1000.0 * latency.percentile(q) for q in (50, 90, 99))
    return {"latency_n": float(latency.n), "latency_p50_ms": p50, "latency_p90_ms": p90,
            "latency_p99_ms": p99, "latency_max_ms": 1000.0 * latency.max, **out}


class LockstepClock:
    """Lockstep: the world waits for every live robot's command for tick k (until
    `lockstep_deadline`), then steps; the truth goes out after the step."""

    lossless = True
    """Perceptions and commands must not be dropped: a lost one would stall the tick."""
    holds_for_restarts = True
    """While a lost robot may still be restarted, the clock stands still."""

    def start(self, world: WorldProcess) -> None:
        pass

    def accepts(self, cmd_tick: int, current: int) -> bool:
        """A command for a tick nobody has perceived yet is not this robot's process'."""
        return cmd_tick <= current

    def exchange(self, world: WorldProcess, tick: int) -> None:
        """Between the perceptions of `tick` going out and the commands being applied."""
        world._collect_lockstep(tick)

    def applied(self, world: WorldProcess, cmd: Command, tick: int) -> None:
        pass

    def after_step(self, world: WorldProcess) -> None:
        if world.sim.tick % world.sc.world.truth_every == 0:
            world._truth_pub.put(world.sim.truth())


class RealtimeClock:
    """Realtime: the world applies, at the end of each wall-clock period, the latest command of
    each robot (normally its answer to this tick) and steps; counts stale commands."""

    lossless = False
    holds_for_restarts = False

    def start(self, world: WorldProcess) -> None:
        self.wall0 = time.monotonic()
        self.tick0 = world.sim.tick  # not 0 after a resume

    def accepts(self, cmd_tick: int, current: int) -> bool:
        return True

    def exchange(self, world: WorldProcess, tick: int) -> None:
        # The commands answering these perceptions arrive while the world waits for the
        # period's end, and are applied then. Stepping the physics first and then waiting would
        # hold the GIL while the commands come in (the zenoh callback that receives them waits
        # for it: ~10 ms with 10 robots) and apply each one a period late. The truth goes out
        # once the robots have answered (or at the period's end): its readers then do not
        # compete with the robots for the CPU.
        boundary = self.wall0 + (tick - self.tick0 + 1) * world.sc.world.control_period
        if tick % world.sc.world.truth_every == 0:
            world._await_answers(tick, boundary)
            world._truth_pub.put(world.sim.truth())
        ahead = boundary - time.monotonic()
        if ahead > 0:
            world._stop.wait(ahead)

    def applied(self, world: WorldProcess, cmd: Command, tick: int) -> None:
        world.applied += 1
        world.stale += cmd.tick != tick

    def after_step(self, world: WorldProcess) -> None:
        pass


class WorldProcess:
    """Wires a Simulation to the bus; `run()` until the stop rule or `stop()`."""

    def __init__(self, scenario: Scenario, node: Node, seed: int,
                 sim_seconds: float | None = None, run_dir: Path | None = None,
                 episodes: int | None = None, stop: threading.Event | None = None,
                 resume_tick: int | None = None, until_explored: bool = False):
        from world.sim import Simulation  # heavy import, only in the world process

        self.sc = scenario
        self.node = node
        self.keys = node.keys
        self.sim = Simulation(scenario, world_rng(seed, len(scenario.robots)))
        self.sim_seconds = sim_seconds
        self.episodes = episodes
        self.until_explored = until_explored
        self.explored = False
        """Whether the `until_explored` rule ended the run."""
        self._delivered: dict[str, int] = {}
        self.run_dir = run_dir
        self.lockstep = scenario.world.clock == "lockstep"
        self.clock = LockstepClock() if self.lockstep else RealtimeClock()
        self._cond = threading.Condition()
        self._stop = stop or threading.Event()
        self._tick = 0
        self._lost_at: dict[str, float] = {}
        self._gave_up: set[str] = set()
        self.duplicate_cmds = 0
        self.future_cmds = 0
        self._latest: dict[str, Command] = {}
        self._alive: set[str] = set()
        self._changes: list[tuple[str, bool]] = []
        self._frozen: set[str] = set()
        self.unknown_cmds = 0
        self.late = 0
        self.deliveries = 0
        ids = set(self.sim.robot_ids)
        self._ids = ids
        self._perc_pubs = {r: node.publisher(self.keys.perception(r), lossless=self.clock.lossless)
                           for r in self.sim.robot_ids}
        self._events_pub = node.publisher(self.keys.events(), lossless=True)
        self._truth_pub = node.publisher(self.keys.truth(), lossless=False)
        self._sent_at: dict[int, float] = {}
        """Monotonic time each recent tick's perceptions went out (for the control-loop latency)."""
        self.latency = LatencyHistogram()
        """Seconds from a perception's publication to its robot's command arriving, per command."""
        self.applied = 0
        self.stale = 0
        """Realtime: commands applied, and those that answered an older perception."""
        self.resumed_from: int | None = None
        """Tick of the snapshot this process started from (None: a fresh start)."""
        if resume_tick is not None:
            self._resume(resume_tick)
        node.subscribe(self.keys.all_cmds(), Command, self._on_cmd)
        node.watch_alive(self.keys.all_alive("robot"), self._on_alive)

    # ------------------------------------------------------------- snapshots

    def snapshot_path(self) -> Path | None:
        return None if self.run_dir is None else RunDir(self.run_dir).snapshot

    def _write_snapshot(self) -> None:
        """The world's state and counters, atomically (temporary file, fsync, rename)."""
        path = self.snapshot_path()
        if path is None:
            return
        data = {"format": "swarm.world.state", "version": 1, "sim": self.sim.snapshot(),
                "delivered": self._delivered, "late": self.late, "deliveries": self.deliveries}
        try:
            atomic_write_json(path, data, separators=(",", ":"))
        except OSError as e:
            log.error("cannot write the world snapshot %s: %s; the previous one is kept", path, e)

    def _resume(self, tick: int) -> None:
        """Start from the last snapshot, with the clock at `tick` (after the last tick anyone
        saw, so that time runs on for the robots); the ticks in between are the gap."""
        path = self.snapshot_path()
        if path is None or not path.exists():
            raise StartupError(f"cannot resume: no world snapshot {path} (give --run-dir of the run)")
        try:
            data = json.loads(path.read_text())
            self.sim.restore(data["sim"])
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise StartupError(f"cannot resume from {path}: {e}") from None
        self.resumed_from = self.sim.tick
        self.sim.tick = max(int(tick), self.sim.tick)
        self._delivered = {str(k): int(v) for k, v in data.get("delivered", {}).items()}
        self.late = int(data.get("late", 0))
        self.deliveries = int(data.get("deliveries", 0))
        log.warning("world resumed from its snapshot of tick %d at tick %d (%d ticks lost)",
                    self.resumed_from, self.sim.tick, self.sim.tick - self.resumed_from)

    # ------------------------------------------------------------- zenoh threads

    def _on_cmd(self, key: str, cmd: Command) -> None:
        rid = self.keys.robot_of(key)
        with self._cond:
            if rid not in self._ids:
                self.unknown_cmds += 1
                return
            if not self.clock.accepts(cmd.tick, self._tick):
                # nobody has seen that perception yet: not a command of this robot's process
                self.future_cmds += 1
                return
            prev = self._latest.get(rid)
            if prev is not None and prev.tick == cmd.tick:
                self.duplicate_cmds += 1
                if self.duplicate_cmds == 1:
                    log.warning("two commands for robot %s at tick %d: is a second process "
                                "running with --id %s?", rid, cmd.tick, rid)
                return
            self._latest[rid] = cmd
            sent = self._sent_at.get(cmd.tick)
            if sent is not None:
                self.latency.add(time.monotonic() - sent)
            self._cond.notify_all()

    def _on_alive(self, role: str, rid: str, present: bool) -> None:
        with self._cond:
            if rid not in self._ids:
                return
            if present:
                self._alive.add(rid)
            else:
                self._alive.discard(rid)
            self._changes.append((rid, present))
            self._cond.notify_all()

    # ---------------------------------------------------------------- main thread

    def stop(self) -> None:
        """Ask the loop to finish after the current tick (signal-safe: the lock is an RLock)."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()

    def _hold_for_restarts(self) -> bool:
        """Lockstep: while a lost robot may still be restarted, the clock stands still.

        Without this the world would run on at full speed while a robot's process restarts,
        and a run with a restart would not be comparable with one without. After
        `world.rejoin_timeout` wall seconds the world gives up on it (`robot_gone`) and goes
        on with its body frozen. Returns True if it waited (liveliness must be looked at again).
        """
        if not self.clock.holds_for_restarts:
            return False
        pending = [r for r in self._frozen if r not in self._gave_up
                   and self.sc.robot(r).restart == "always"]
        if not pending:
            return False
        now = time.monotonic()
        timeout = self.sc.world.rejoin_timeout
        expired = [r for r in pending if now - self._lost_at[r] >= timeout]
        for r in sorted(expired):
            self._gave_up.add(r)
            log.warning("robot %s did not come back within %g s; going on without it", r, timeout)
            self._emit(WorldEvent("robot_gone", self.sim.tick, self.sim.t, robot=r))
        if len(expired) == len(pending):
            return False
        left = min(self._lost_at[r] + timeout for r in pending if r not in expired) - now
        with self._cond:
            if not self._changes and not self._stop.is_set():
                self._cond.wait(min(max(left, 0.0), 0.5))
        return True

    def _emit(self, ev: WorldEvent) -> None:
        if ev.kind == "delivered":
            self.deliveries += 1
            self._delivered[ev.robot] = self._delivered.get(ev.robot, 0) + 1
        self._events_pub.put(WorldEvent(ev.kind, ev.tick, ev.t, ev.robot, ev.object, ev.base,
                                        time.time(), ev.detail))

    def _wait_for_robots(self) -> None:
        deadline = time.monotonic() + self.sc.world.start_timeout
        with self._cond:
            while self._alive != self._ids:
                left = deadline - time.monotonic()
                if self.resumed_from is not None and (left <= 0 or self._stop.is_set()):
                    # a restart: a robot that is gone for good must not keep the run from going on
                    for rid in sorted(self._ids - self._alive):
                        self._changes.append((rid, False))
                    return
                if left <= 0 or self._stop.is_set():
                    missing = ", ".join(sorted(self._ids - self._alive))
                    raise StartupError(
                        f"robots not alive after {self.sc.world.start_timeout:g} s: {missing} "
                        "(start them with `swarm robot CONFIG --id ID`)")
                self._cond.wait(min(left, 0.2))
            self._changes.clear()

    def _apply_liveliness(self) -> None:
        with self._cond:
            changes, self._changes = self._changes, []
        for rid, present in changes:
            if present and rid in self._frozen:
                self._frozen.discard(rid)
                self._gave_up.discard(rid)
                self._lost_at.pop(rid, None)
                self.sim.unfreeze(rid)
                self._latest.pop(rid, None)
                self._emit(WorldEvent("robot_joined", self.sim.tick, self.sim.t, robot=rid))
            elif not present and rid not in self._frozen:
                self._frozen.add(rid)
                self._lost_at[rid] = time.monotonic()
                self.sim.freeze(rid)
                self._emit(WorldEvent("robot_lost", self.sim.tick, self.sim.t, robot=rid))

    def _collect_lockstep(self, tick: int) -> None:
        deadline = time.monotonic() + self.sc.world.lockstep_deadline
        with self._cond:
            while not self._stop.is_set():
                waiting = [r for r in self._alive
                           if r not in self._frozen and self._latest.get(r, _NONE).tick != tick]
                if not waiting:
                    break
                left = deadline - time.monotonic()
                if left <= 0:
                    for r in sorted(waiting):
                        self.late += 1
                        self._emit(WorldEvent("late", tick, self.sim.t, robot=r))
                    break
                self._cond.wait(left)

    def _await_answers(self, tick: int, until: float) -> None:
        """Realtime: wait until every robot in the run has answered `tick`, or until `until`."""
        with self._cond:
            while not self._stop.is_set():
                if all(self._latest.get(r, _NONE).tick == tick
                       for r in self._alive if r not in self._frozen):
                    return
                left = until - time.monotonic()
                if left <= 0:
                    return
                self._cond.wait(left)

    def run(self) -> dict[str, float]:
        """Run until the stop rule; returns the counters also sent in the `end` event."""
        self.node.declare_alive("world", "world")
        self._wait_for_robots()
        wall0 = time.monotonic()
        self.clock.start(self)
        if self.resumed_from is None:
            self._emit(WorldEvent("start", 0, 0.0, detail={"robots": float(len(self._ids))}))
            self._write_snapshot()  # a world that dies before the first periodic one can resume
        else:
            self._emit(WorldEvent("world_resumed", self.sim.tick, self.sim.t, detail={
                "snapshot_tick": float(self.resumed_from),
                "lost_ticks": float(self.sim.tick - self.resumed_from)}))
        while not self._stop.is_set():
            if self.sim_seconds is not None and self.sim.t >= self.sim_seconds - 1e-9:
                break
            if self.episodes is not None and all(
                    self._delivered.get(r, 0) >= self.episodes for r in self._ids):
                break
            if self.until_explored:
                with self._cond:
                    self.explored = all(self._latest.get(r, _NONE).done for r in self._ids)
                if self.explored:
                    break
            self._apply_liveliness()
            if self._hold_for_restarts():
                continue
            tick = self.sim.tick
            with self._cond:
                self._tick = tick
            # encoded first, then put one after the other: the latency clock starts as the
            # first one goes out
            payloads = {rid: codec.encode(perc) for rid, perc in self.sim.perceptions().items()
                        if rid not in self._frozen}
            with self._cond:
                self._sent_at[tick] = time.monotonic()
                self._sent_at.pop(tick - LATENCY_TICKS, None)
            for rid, payload in payloads.items():
                self._perc_pubs[rid].put_raw(payload)
            self.clock.exchange(self, tick)
            with self._cond:
                latest = dict(self._latest)
            for rid, cmd in latest.items():
                if rid not in self._frozen:
                    self.sim.apply(rid, cmd)
                    self.clock.applied(self, cmd, tick)
            delivered = False
            for ev in self.sim.step():
                self._emit(ev)
                delivered = delivered or ev.kind == "delivered"
            self.clock.after_step(self)
            if delivered or self.sim.tick % self.sc.world.snapshot_every == 0:
                self._write_snapshot()  # after a delivery too: a resume must not deliver it again
        wall = time.monotonic() - wall0
        self.wall_seconds = wall
        # Only simulated quantities here: events.jsonl keeps wall-clock values in `wall` alone.
        counters = {
            "ticks": float(self.sim.tick), "sim_seconds": self.sim.t, "late": float(self.late),
            "dropped": float(self.node.drops.total), "unknown_cmds": float(self.unknown_cmds),
            "duplicate_cmds": float(self.duplicate_cmds), "future_cmds": float(self.future_cmds),
            "deliveries": float(self.deliveries),
            **({"explored": float(self.explored)} if self.until_explored else {}),
        }
        if self.run_dir is not None:
            try:
                self.sim.render_png(RunDir(self.run_dir).arena)
            except Exception:
                log.exception("rendering the arena failed")
            # wall-clock figures stay out of events.jsonl (a replay compares it): their own file
            latency = RunDir(self.run_dir).latency
            try:
                latency.write_text(json.dumps(latency_counters(self.latency, self.applied, self.stale)))
            except OSError as e:
                log.error("cannot write %s: %s", latency.name, e)
        self._emit(WorldEvent("end", self.sim.tick, self.sim.t, detail=counters))
        return counters

    def close(self) -> None:
        self.sim.close()


_NONE = Command(tick=-1)
