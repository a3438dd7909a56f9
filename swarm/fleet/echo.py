"""`swarm bench echo`: the control loop's latency with trivial processes in place of the robots.

A router and N echo processes (swarm/bus/echo.py) as real processes, driven as the world drives
a realtime fleet: every period one payload of a perception's size per process, put one after
the other, each answer timed from before the first put. Beside `swarm bench soak` at the same
N it splits the soak's latency into the floor of the bus and the processes' wake-ups on these
cores, and what the robots add (issue 21: 20 robots in realtime within 10 ms at p99).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from swarm.bus.echo import Driver
from swarm.bus.session import client_endpoint, client_spec, free_tcp_endpoint
from swarm.errors import SwarmError
from swarm.fleet.spawn import Child, swarm_argv
from swarm.fleet.supervisor import ROUTER_START_TIMEOUT, wait_listening

FLEET = "echo"


def percentiles_ms(values: list[float]) -> dict[str, float]:
    """p50, p90, p99 and max of latencies in seconds, in ms (NaN when there are none)."""
    if not values:
        return {k: float("nan") for k in ("p50_ms", "p90_ms", "p99_ms", "max_ms")}
    a = 1000.0 * np.asarray(values)
    p50, p90, p99 = np.percentile(a, [50, 90, 99])
    return {"p50_ms": float(p50), "p90_ms": float(p90), "p99_ms": float(p99), "max_ms": float(a.max())}


def bench_echo(counts: list[int], seconds: float = 30.0, period: float = 0.1,
               payload_bytes: int = 1400, log_dir: Path | None = None) -> list[dict]:
    """One row per process count: answers, latency percentiles over every answer and over each
    tick's last answer, stale answers (after the next tick went out)."""
    if not seconds > 0 or not period > 0:
        raise SwarmError("--seconds and --period must be positive")
    if payload_bytes < 4:
        raise SwarmError(f"--payload: {payload_bytes} bytes; give at least 4 (the tick number)")
    rows = []
    with tempfile.TemporaryDirectory(prefix="swarm-echo-") as tmp:
        logs = log_dir or Path(tmp)
        for n in counts:
            listen = free_tcp_endpoint()
            router = Child("router", swarm_argv("router", "--listen", listen), logs / f"router-{n}.log")
            router.start()
            echoes: list[Child] = []
            driver = None
            try:
                wait_listening(listen, router, ROUTER_START_TIMEOUT)
                connect = client_endpoint(listen)
                for i in range(n):
                    c = Child(f"echo{i}", [sys.executable, "-m", "swarm.bus.echo", "--connect",
                                           connect, "--fleet", FLEET, "--index", str(i)],
                              logs / f"echo-{n}-{i}.log")
                    c.start()
                    echoes.append(c)
                driver = Driver(client_spec(connect, connect_timeout=10.0), FLEET, n, payload_bytes)
                if not driver.wait_ready(60.0):
                    raise SwarmError(f"{n - driver.ready} of {n} echo processes did not start "
                                     f"within 60 s (logs in {logs})")
                driver.run(seconds, period)
                ticks = int(round(seconds / period))
                rows.append({"processes": n, "ticks": ticks, "answers": len(driver.latencies),
                             "complete_ticks": len(driver.last), "stale": driver.stale,
                             "payload_bytes": payload_bytes, "period_s": period,
                             **{f"all_{k}": v for k, v in percentiles_ms(driver.latencies).items()},
                             **{f"last_{k}": v for k, v in percentiles_ms(driver.last).items()}})
            finally:
                if driver is not None:
                    driver.close()
                for c in echoes:
                    c.stop(timeout=3.0)
                router.stop(timeout=3.0)
    return rows
