"""What the robots of one run learned, read from its run directory (`swarm learned`, `swarm demo`).

- deliveries per base over time, in `bins` equal spans of the run (events.jsonl), and per robot
  the share of its deliveries that went to the best base after its first delivery there (the
  §8.6 measure of experiments.metrics);
- per learning robot, from its last status: regions of the strategy, experience, episodes and
  what imitation brought (stretches watched, traces recognised, episodes imported);
- whom each robot imported episodes from (knowledge checkpoints, "imitation" -> "counters" ->
  "per_demonstrator").

Reads files only; nothing is re-run.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from pathlib import Path

from swarm import config as cfgmod
from swarm.errors import SwarmError
from swarm.experiment.recognition import knowledge_sections
from swarm.rundir import BadLine, RunDir, read_jsonl

STATUS_KEYS = {"regions": "regions", "experience": "experience", "episodes": "episodes",
               "imitation_attempts": "watched stretches", "imitation_traces": "traces recognised",
               "imitation_episodes": "episodes imported"}
"""Status extras reported per robot, with their labels."""


def _jsonl(path: Path) -> list[dict]:
    if not path.is_file():
        raise SwarmError(f"{path.parent}: no {path.name}; give the run directory of a `swarm up`")
    try:
        return read_jsonl(path, strict=True)
    except BadLine as e:
        raise SwarmError(str(e)) from None


def what_was_learned(run_dir: Path, bins: int = 6) -> dict:
    """The summary as plain data (see the module docstring)."""
    run_dir = Path(run_dir)
    if bins < 1:
        raise SwarmError(f"--bins: {bins} is out of range; use a positive integer")
    rd = RunDir(run_dir)
    cfg = rd.config
    if not cfg.is_file():
        raise SwarmError(f"{run_dir}: no {cfg.name}; give the run directory of a `swarm up`")
    sc = cfgmod.load(cfg)
    bases = [b.id for b in sc.world.bases]
    best = max(sc.world.bases, key=lambda b: b.value).id if bases else None
    events = _jsonl(rd.events)
    deliveries = [e for e in events if e.get("kind") == "delivered"]
    end = max([e.get("t", 0.0) for e in events] or [0.0])
    summary = rd.summary
    if summary.is_file():
        end = max(end, float(json.loads(summary.read_text()).get("sim_seconds") or 0.0))
    width = end / bins if end > 0 else 1.0
    spans = [(i * width, (i + 1) * width) for i in range(bins)]
    per_span = [Counter() for _ in spans]
    per_robot: dict[str, list[str]] = defaultdict(list)
    for e in deliveries:
        i = min(int(e["t"] / width), bins - 1)
        per_span[i][e["base"]] += 1
        per_robot[e["robot"]].append(e["base"])
    last: dict[str, dict] = {}
    for s in _jsonl(rd.status):
        last[s["id"]] = s
    try:
        imitation = knowledge_sections(run_dir, "imitation")
    except SwarmError:
        imitation = {}
    robots = {}
    for r in sc.robots:
        got = per_robot.get(r.id, [])
        after = got[got.index(best) + 1:] if best in got else []
        extra = (last.get(r.id) or {}).get("extra") or {}
        counters = (imitation.get(r.id) or {}).get("counters") or {}
        robots[r.id] = {
            "controller": r.controller,
            "deliveries": dict(Counter(got)),
            "best_after_first": [after.count(best), len(after)] if best in got else None,
            **{k: int(extra[k]) for k in STATUS_KEYS if k in extra},
            "imported_from": dict(sorted((counters.get("per_demonstrator") or {}).items())),
        }
    return {"run_dir": str(run_dir), "scenario": sc.scenario.name, "sim_seconds": end,
            "bases": {b.id: b.value for b in sc.world.bases}, "best_base": best,
            "spans": [{"from": a, "to": b, "deliveries": {k: per_span[i].get(k, 0) for k in bases}}
                      for i, (a, b) in enumerate(spans)],
            "robots": robots}


def render(data: dict, console) -> None:
    """Print the summary as rich tables."""
    from rich.table import Table

    bases = list(data["bases"])
    t = Table(title=f"deliveries per base over time ({data['scenario']}, "
                    f"{data['sim_seconds']:.0f} simulated s)")
    t.add_column("simulated s")
    for b in bases:
        t.add_column(f"{b} ({data['bases'][b]:g})", justify="right")
    t.add_column(f"share {data['best_base']}", justify="right")
    for s in data["spans"]:
        n = sum(s["deliveries"].values())
        share = f"{s['deliveries'].get(data['best_base'], 0) / n:.0%}" if n else "-"
        t.add_row(f"{s['from']:.0f}-{s['to']:.0f}", *[str(s["deliveries"][b]) for b in bases], share)
    console.print(t)
    r = Table(title="per robot")
    for col in ("robot", "deliveries", f"{data['best_base']} after its first", "regions",
                "experience", "watched / traces / imported", "imported from"):
        r.add_column(col)
    for rid, v in data["robots"].items():
        ba = v["best_after_first"]
        imit = ("/".join(str(v.get(k, "-")) for k in
                         ("imitation_attempts", "imitation_traces", "imitation_episodes"))
                if "imitation_attempts" in v else "-")
        r.add_row(rid, ", ".join(f"{b} {n}" for b, n in sorted(v["deliveries"].items())) or "-",
                  f"{ba[0]}/{ba[1]}" if ba else "never", str(v.get("regions", "-")),
                  str(v.get("experience", "-")), imit,
                  ", ".join(f"{d} {n}" for d, n in v["imported_from"].items()) or "-")
    console.print(r)
