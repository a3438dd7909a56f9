"""`swarm bench fleet`: lockstep fleets of N robots as real processes.

The fleet is the scenario's first robot copied N times (random places), scripted unless the
caller names the controller, skills and imitation of the copies (issue 21: fleets of learning
robots). While it runs, every robot process's CPU time (utime + stime from /proc/<pid>/stat)
and resident memory are sampled with the world's tick, so a row also gives each robot's CPU per
tick and its memory (Linux; the figures are NaN elsewhere).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import threading
from pathlib import Path

from swarm import config as cfgmod
from swarm.config import ObjectConfig, Scenario
from swarm.fleet.supervisor import Supervisor
from swarm.rundir import RunDir

_TICKS_PER_S = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def scale_scenario(sc: Scenario, n: int, **robot: object) -> Scenario:
    """The scenario with n copies of its first robot (random places; `robot` overrides fields of
    the copies, e.g. controller="learning") and at least n objects."""
    template = dataclasses.replace(sc.robots[0], position=None, yaw=None, count=1)
    robots = tuple(dataclasses.replace(template, id=f"b{i}") for i in range(1, n + 1))
    have = sum(o.count for o in sc.world.objects)
    objects = sc.world.objects
    if have < n:
        objects = (*objects, ObjectConfig(count=n - have))
    world = dataclasses.replace(sc.world, objects=objects, clock="lockstep")
    out = dataclasses.replace(sc, robots=robots, world=world)
    if not robot:
        return out
    # the overrides are checked as a scenario file is (ConfigError naming the key and what is allowed)
    data = cfgmod.to_dict(out)
    for table in data["robots"]:
        table.update(robot)
    return cfgmod.from_dict(data, "the benchmark's robots")


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process in seconds, None if it is gone (or not Linux)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / _TICKS_PER_S
    except (OSError, ValueError, IndexError):
        return None


class _Sampler:
    """Per process of a running fleet: (tick, CPU s, RSS MiB) every `every` wall seconds."""

    def __init__(self, sup: Supervisor, run_dir: Path, every: float = 0.5):
        self.sup, self.run_dir, self.every = sup, run_dir, every
        self.samples: dict[str, list[tuple[int, float, float]]] = {}
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="bench-sampler", daemon=True)

    def __enter__(self) -> _Sampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        self._thread.join(5.0)

    def _loop(self) -> None:
        from swarm.fleet.soak import rss_mb  # soak.py builds its fleets with scale_scenario

        while not self._done.wait(self.every):
            try:
                procs = json.loads(RunDir(self.run_dir).processes.read_text())
            except (OSError, ValueError):
                continue
            tick = self.sup.tick
            for name, info in procs.items():
                pid = info.get("pid")
                cpu, mb = (cpu_seconds(pid), rss_mb(pid)) if pid else (None, None)
                if cpu is not None and mb is not None:
                    self.samples.setdefault(f"{name}:{pid}", []).append((tick, cpu, mb))

    def per_tick(self, prefix: str) -> tuple[float, float]:
        """Mean over the processes named `prefix`* of (CPU ms per tick, last RSS MiB)."""
        cpu, rss = [], []
        for key, s in self.samples.items():
            s = [x for x in s if x[0] > 0]  # from the first tick on: start-up (imports) left out
            if not key.split(":")[0].startswith(prefix) or len(s) < 2 or s[-1][0] <= s[0][0]:
                continue
            cpu.append(1e3 * (s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0]))
            rss.append(s[-1][2])
        mean = lambda xs: sum(xs) / len(xs) if xs else math.nan  # noqa: E731
        return mean(cpu), mean(rss)


def bench_fleet(sc: Scenario, counts: list[int], sim_seconds: float = 20.0, secure: bool = False,
                **robot: object) -> list[dict]:
    """One row per robot count: robots, ticks_per_s, rtf, wall_seconds, late, and per robot its
    CPU ms per tick and RSS (secure mode: authentication and access control at the router,
    swarm/bus/security.py); `robot` overrides fields of the robots (`scale_scenario`)."""
    rows = []
    for n in counts:
        with tempfile.TemporaryDirectory(prefix="swarm-bench-") as tmp:
            sup = Supervisor(scale_scenario(sc, n, **robot), Path(tmp), seed=sc.scenario.seed,
                             sim_seconds=sim_seconds, secure=secure)
            with _Sampler(sup, Path(tmp)) as sampler:
                code = sup.run()
            s = sup.summary
        wall = s["wall_seconds"]
        robot_cpu, robot_rss = sampler.per_tick("b")
        world_cpu, world_rss = sampler.per_tick("world")
        rows.append({"robots": n, "ticks_per_s": s["ticks"] / wall if wall else 0.0,
                     "rtf": s["rtf"], "wall_seconds": wall, "late": s["late_commands"]["total"],
                     "robot_cpu_ms_per_tick": robot_cpu, "robot_rss_mb": robot_rss,
                     "world_cpu_ms_per_tick": world_cpu, "world_rss_mb": world_rss,
                     "secure": secure, "ok": code == 0})
    return rows
