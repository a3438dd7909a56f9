"""A lockstep run in one process: the world's `Simulation` and every robot's `Robot` core, with
no bus in between.

It follows the world process' lockstep loop tick for tick: perceptions of tick k to every
robot, each robot's command for k applied, one control period stepped. With `roundtrip` (the
default) every perception and command goes through the wire codec (msgpack) as on the bus, so a
run here is the fleet's run with the same seed, and a tool can stop at any tick and look inside
any robot (`swarm debug`). What it leaves out is what only processes have: liveliness,
restarts, deadlines, checkpoints, the supervisor's files.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from swarm.bus import codec
from swarm.config import Scenario
from swarm.protocol import Command, Perception, WorldEvent
from swarm.robot.core import Robot
from swarm.seeding import world_rng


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

    def deliveries(self) -> list[WorldEvent]:
        return [e for e in self.events if e.kind == "delivered"]


def run(scenario: Scenario, seed: int, sim_seconds: float | None = None,
        episodes: int | None = None, roundtrip: bool = True,
        on_tick: Callable[[InprocRun, dict[str, Perception]], bool | None] | None = None,
        on_start: Callable[[Robot], None] | None = None) -> InprocRun:
    """Run until `sim_seconds` or until every robot has `episodes` deliveries (as the world
    process' stop rule); `on_start(robot)` for each robot before the first tick,
    `on_tick(run, perceptions)` after each robot has answered (True stops)."""
    from world.sim import Simulation  # pybullet only behind world/

    if sim_seconds is None and episodes is None:
        raise ValueError("give sim_seconds or episodes")
    out = InprocRun(robots={})
    with Simulation(scenario, world_rng(seed, len(scenario.robots))) as sim:
        out.robots = {rid: Robot(scenario, rid, seed) for rid in sim.robot_ids}
        out.sim = sim
        for robot in out.robots.values():
            if on_start is not None:
                on_start(robot)
        delivered = dict.fromkeys(sim.robot_ids, 0)
        while True:
            if sim_seconds is not None and sim.t >= sim_seconds - 1e-9:
                break
            if episodes is not None and all(n >= episodes for n in delivered.values()):
                break
            percs = sim.perceptions()
            for rid, p in percs.items():
                if roundtrip:
                    p = codec.decode(codec.encode(p), Perception)
                cmd = out.robots[rid].step(p)
                if roundtrip:
                    cmd = codec.decode(codec.encode(cmd), Command)
                sim.apply(rid, cmd)
                out.commands[rid] = cmd
            for ev in sim.step():
                out.events.append(ev)
                if ev.kind == "delivered" and ev.robot in delivered:
                    delivered[ev.robot] += 1
            out.ticks, out.sim_seconds = sim.tick, sim.t
            if on_tick is not None and on_tick(out, percs):
                break
    return out
