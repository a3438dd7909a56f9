"""`summary.json` of a run: deliveries per robot and base, time, real-time factor, counters."""

from __future__ import annotations

import json
import time
from typing import TYPE_CHECKING

from swarm.rundir import RunDir

if TYPE_CHECKING:
    from swarm.fleet.spawn import Child
    from swarm.fleet.supervisor import Supervisor


def build_summary(sup: Supervisor, children: list[Child], interrupted: bool) -> dict:
    """Everything a user or an experiment needs to know of a finished run."""
    end = sup.end.detail if sup.end else {}
    sim_seconds = end.get("sim_seconds", sup.sim_t)
    if sup.end_wall is not None and sup.started_wall is not None:
        wall = sup.end_wall - sup.started_wall  # from the world's start to its end
    else:
        wall = time.monotonic() - (sup.started_wall or sup.wall_start)
    views = sup.views
    rd = sup.run_dir
    return {
        "scenario": sup.sc.scenario.name,
        "seed": sup.seed,
        "clock": sup.sc.world.clock,
        "completed": sup.end is not None and not interrupted,
        "interrupted": interrupted,
        "failures": sup.failures,
        "ticks": int(end.get("ticks", sup.tick)),
        "sim_seconds": round(sim_seconds, 6),
        "wall_seconds": round(wall, 3),
        "rtf": round(sim_seconds / wall, 3) if wall > 0 else 0.0,
        "deliveries": {
            "total": sum(sup.per_base.values()),
            "per_robot": {r: v.deliveries for r, v in views.items()},
            "per_base": {b.id: sup.per_base.get(b.id, 0) for b in sup.sc.world.bases},
        },
        "late_commands": {
            "total": sum(v.late for v in views.values()),
            "per_robot": {r: v.late for r, v in views.items()},
        },
        "dropped_messages": {
            "world": int(end.get("dropped", 0)),
            "unknown_robot_cmds": int(end.get("unknown_cmds", 0)),
            "future_tick_cmds": int(end.get("future_cmds", 0)),
            "duplicate_cmds": int(end.get("duplicate_cmds", 0)),
            "robots": {r: v.dropped for r, v in views.items()},
        },
        "restarts": {c.name: c.restarts for c in children if c.name not in ("world", "router")},
        "router_restarts": next((c.restarts for c in children if c.name == "router"), 0),
        "hangs": {r: v.hangs for r, v in views.items()},
        "latency_ms": _latency(rd),
        "world_restarts": next((c.restarts for c in children if c.name == "world"), 0),
        "exit_codes": {c.name: c.exit_codes + ([c.poll()] if c.poll() is not None else [])
                       for c in children},
        "router": sup.listen,
        "files": RunDir(rd).files(),
    }


def _latency(run_dir) -> dict[str, float]:
    """The world's control-loop latency figures (world/process.py, latency.json), if written."""
    try:
        return json.loads(RunDir(run_dir).latency.read_text())
    except (OSError, ValueError):
        return {}
