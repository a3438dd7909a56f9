"""`swarm bench fleet`: lockstep fleets of N scripted robots as real processes."""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

from swarm.config import ObjectConfig, Scenario
from swarm.fleet.supervisor import Supervisor


def scale_scenario(sc: Scenario, n: int) -> Scenario:
    """The scenario with n copies of its first robot (random places) and at least n objects."""
    template = dataclasses.replace(sc.robots[0], position=None, yaw=None, count=1)
    robots = tuple(dataclasses.replace(template, id=f"b{i}") for i in range(1, n + 1))
    have = sum(o.count for o in sc.world.objects)
    objects = sc.world.objects
    if have < n:
        objects = (*objects, ObjectConfig(count=n - have))
    world = dataclasses.replace(sc.world, objects=objects, clock="lockstep")
    return dataclasses.replace(sc, robots=robots, world=world)


def bench_fleet(sc: Scenario, counts: list[int], sim_seconds: float = 20.0, secure: bool = False
                ) -> list[dict]:
    """One row per robot count: robots, ticks_per_s, rtf, wall_seconds, late (secure mode:
    authentication and access control at the router, swarm/bus/security.py)."""
    rows = []
    for n in counts:
        with tempfile.TemporaryDirectory(prefix="swarm-bench-") as tmp:
            sup = Supervisor(scale_scenario(sc, n), Path(tmp), seed=sc.scenario.seed,
                             sim_seconds=sim_seconds, secure=secure)
            code = sup.run()
            s = sup.summary
        wall = s["wall_seconds"]
        rows.append({"robots": n, "ticks_per_s": s["ticks"] / wall if wall else 0.0,
                     "rtf": s["rtf"], "wall_seconds": wall, "late": s["late_commands"]["total"],
                     "secure": secure, "ok": code == 0})
    return rows
