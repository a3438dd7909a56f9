"""`swarm bench soak`: a realtime fleet run for a long wall time, watched for what degrades.

Two things are recorded (issue 8's endurance goal: 10 robots for an hour, p99 latency under
10 ms, memory growing less than 10 %):

- the control-loop latency, from each perception's publication by the world to its robot's
  command arriving at the world (the world measures it, `world/process.py`, and writes its
  percentiles to `latency.json`); the command is applied at the next period boundary, which is
  the clock's wait, not a cost;
- every process's resident memory (VmRSS from /proc, Linux), sampled every `sample_every` wall
  seconds from the pids in `processes.json`. Growth is the last sample against the first one
  taken after a warm-up (`warm_up`: a tenth of the run, at least 10 s): imports and the first
  learning allocate what a process keeps, and that is not a leak.
"""

from __future__ import annotations

import dataclasses
import json
import threading
import time
from pathlib import Path

from swarm.config import Scenario
from swarm.fleet.bench import scale_scenario
from swarm.fleet.supervisor import Supervisor
from swarm.rundir import RunDir


def rss_mb(pid: int) -> float | None:
    """Resident memory of a process in MiB, None if it is gone (or not Linux)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError):
        return None
    return None


def _sample(run_dir: Path, t0: float, samples: dict[str, list[tuple[float, float]]],
            pids: dict[str, int]) -> None:
    try:
        procs = json.loads(RunDir(run_dir).processes.read_text())
    except (OSError, ValueError):
        return
    now = time.monotonic() - t0
    for name, info in procs.items():
        pid = info.get("pid")
        mb = rss_mb(int(pid)) if pid else None
        if mb is None:
            continue
        # a restarted process is another process: its own series ("r1 (pid 1234)")
        first = pids.setdefault(name, pid)
        key = name if pid == first else f"{name} (pid {pid})"
        samples.setdefault(key, []).append((round(now, 2), round(mb, 2)))


def warm_up(wall_seconds: float) -> float:
    """Seconds of the run before the memory baseline: a tenth of it, at least 10 s (the processes
    start and import within those), at most half of it."""
    return min(max(0.1 * wall_seconds, 10.0), 0.5 * wall_seconds)


def growth(series: list[tuple[float, float]], wall_seconds: float) -> dict[str, float]:
    """Baseline (first sample after the warm-up), last sample and growth in % of the baseline."""
    if len(series) < 2:
        return {"baseline_mb": float("nan"), "last_mb": float("nan"), "growth_pct": float("nan")}
    warm = [s for s in series[1:] if s[0] >= warm_up(wall_seconds)] or series[1:]
    base, last = warm[0][1], series[-1][1]
    return {"baseline_mb": base, "last_mb": last, "growth_pct": 100.0 * (last - base) / base}


def soak(sc: Scenario, run_dir: Path, wall_seconds: float, robots: int | None = None,
         sample_every: float = 5.0) -> dict:
    """Run the fleet in realtime for `wall_seconds`; latency percentiles and memory per process."""
    if robots is not None:
        sc = scale_scenario(sc, robots)
    sc = dataclasses.replace(sc, world=dataclasses.replace(sc.world, clock="realtime"))
    sup = Supervisor(sc, run_dir, seed=sc.scenario.seed, wall_seconds=wall_seconds)
    samples: dict[str, list[tuple[float, float]]] = {}
    pids: dict[str, int] = {}
    done = threading.Event()
    t0 = time.monotonic()

    def sampler() -> None:
        while not done.wait(sample_every):
            _sample(run_dir, t0, samples, pids)

    th = threading.Thread(target=sampler, name="soak-sampler", daemon=True)
    th.start()
    try:
        code = sup.run()
    finally:
        done.set()
        th.join(5.0)
    s = sup.summary
    return {"scenario": sc.scenario.name, "robots": len(sc.robots), "wall_seconds": wall_seconds,
            "ok": code == 0, "sim_seconds": s["sim_seconds"], "late": s["late_commands"]["total"],
            "latency_ms": s.get("latency_ms", {}),
            "memory": {name: {**growth(series, wall_seconds), "samples": series}
                       for name, series in sorted(samples.items())}}
