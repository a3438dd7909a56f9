"""`swarm debug`: an exact in-process replay of a lockstep run that records every decision.

The run is `swarm.fleet.inproc` (the fleet's lockstep run with the same seed, through the wire
codec); each learning robot's controller reports every interaction it records
(`LearningController.on_interaction`), and this module writes them one JSON line each:

    {"robot", "t", "o", "s", "a", "action", "d", "r", "rho", "failed", "why", "robot_near",
     "o2", "s2", "next", "holding", "q", "n", "f", "regions", "change"}

`o` -> `o2` is the interaction (Eq. 5.1) in the region `s` it started in, `q`/`n`/`f` the Q values,
counts and failure rates of every action in the region of `o2` after the strategy learned from
it, `next` the action then chosen, `change` the split or merge it caused, `why` the reason a
failed skill gave (SkillStep.why) and `robot_near` the distance of the nearest robot in view
when it ended. Episodes an imitating robot imports (§8.5) are written too, one line each:

    {"robot", "kind": "import", "t", "demonstrator", "actions", "durations", "r", "rho", "holding", "o"}

(`holding`: whether the imported interaction starts with the object held, from o[0]; `o` the
m + 1 observations as the importer reconstructed them). The
summary's `imports` compares them with the truth: for each delivery to a base by another
robot, what the importers credited its reward to (the imported interaction whose r is the
largest within `MATCH_SECONDS` after it). The summary says,
per robot, what the issue of converging in company asks: deliveries per base, the share of the
best base after the first visit, what the robot did while holding an object and how its carries
ended, and the abstraction (regions, splits, merges).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from swarm.config import Scenario
from swarm.fleet import inproc
from swarm.robot.core import Robot

MATCH_SECONDS = 2.0
"""An imported reward belongs to a delivery when its interaction ends this soon after it."""


def best_base_share(bases: list[str], best: str) -> tuple[int, int]:
    """(deliveries to `best` after the first one there, deliveries after it): the share of the
    best base after the first visit."""
    if best not in bases:
        return 0, 0
    later = bases[bases.index(best) + 1:]
    return sum(b == best for b in later), len(later)


def trace(scenario: Scenario, seed: int, sim_seconds: float, out: Path | None = None,
          robots: list[str] | None = None, run_dir: Path | None = None) -> dict[str, Any]:
    """Run in process, write the decisions of `robots` (all learners if None) to `out` (JSON
    lines) and, with `run_dir`, the run's files there; return the summary."""
    records: dict[str, list[dict]] = {}
    imports: dict[str, list[dict]] = {}
    fh = open(out, "w") if out is not None else None  # noqa: SIM115 (closed below)

    def attach(robot: Robot) -> None:
        ctl = robot.controller
        if not hasattr(ctl, "on_interaction") or (robots and robot.id not in robots):
            return
        names = [s.name for s in ctl.skills]
        mine = records.setdefault(robot.id, [])

        def hook(d: dict, rid: str = robot.id) -> None:
            st = d.pop("strategy")
            s2 = d["s2"]
            m = st.model
            rec = {"robot": rid, **d, "action": names[d["a"]] if d["a"] < len(names) else str(d["a"]),
                   "q": [round(float(q), 4) for q in m.sweeping.q_values(s2)],
                   "n": [m.smdp.n_sa(s2, a) for a in range(st.n_actions)],
                   "f": [round(m.smdp.failure_rate(s2, a), 4) for a in range(st.n_actions)],
                   "regions": st.n_regions}
            mine.append(rec)
            if fh is not None:
                fh.write(json.dumps(rec) + "\n")
            st.last_change = None

        ctl.on_interaction = hook
        imitator = getattr(ctl, "imitator", None)
        if imitator is None:
            return
        step = imitator.step

        def watched(p, *args, rid: str = robot.id, **kw):
            eps = step(p, *args, **kw)
            for ep in eps:
                rec = {"robot": rid, "kind": "import", "t": float(p.t),
                       "demonstrator": ep.demonstrator,
                       "actions": [names[a] if a < len(names) else str(a) for a in ep.actions],
                       "durations": [round(float(d), 3) for d in ep.durations],
                       "r": [round(float(r), 3) for r, _ in ep.reward_splits],
                       "rho": [round(float(x), 5) for _, x in ep.reward_splits],
                       "holding": [bool(o[0] == 0.0) for o in ep.observations[:-1]],
                       "o": [[round(float(x), 3) for x in o] for o in ep.observations]}
                imports.setdefault(rid, []).append(rec)
                if fh is not None:
                    fh.write(json.dumps(rec) + "\n")
            return eps

        imitator.step = watched

    try:
        run = inproc.run(scenario, seed, sim_seconds=sim_seconds, on_start=attach, run_dir=run_dir)
    finally:
        if fh is not None:
            fh.close()
    return summarize(scenario, run, records, imports)


def credited(deliveries: list[tuple[float, str, str]], imports: list[dict],
             threshold: float = 1.0) -> dict[str, dict[str, int]]:
    """For each base, what one importer credited the deliveries there to: action (with
    "holding" or "empty" as the interaction started) -> count of deliveries. A delivery's credit
    is the interaction with the largest r >= `threshold` among the episodes imported within
    MATCH_SECONDS after it (the LED's jump ends the demonstrator's window, so its episodes come
    then); "not imported" if there is none. `deliveries`: (t, robot, base) of the other robots;
    `imports`: the importer's records."""
    out: dict[str, dict[str, int]] = {}
    for t, who, base in deliveries:
        best = None
        for rec in imports:
            if rec["demonstrator"] != who or not 0.0 <= rec["t"] - t <= MATCH_SECONDS:
                continue
            for a, r, held in zip(rec["actions"], rec["r"], rec["holding"]):
                if r >= threshold and (best is None or r > best[0]):
                    best = (r, a, held)
        key = (f"{best[1]} ({'holding' if best[2] else 'empty'})" if best else "not imported")
        row = out.setdefault(base, {})
        row[key] = row.get(key, 0) + 1
    return out


def summarize(scenario: Scenario, run: inproc.InprocRun, records: dict[str, list[dict]],
              imports: dict[str, list[dict]] | None = None) -> dict:
    values = {b.id: b.value for b in scenario.world.bases}
    best = max(values, key=values.get) if values else ""
    per: dict[str, Any] = {}
    for rid, robot in run.robots.items():
        bases = [e.base for e in run.deliveries() if e.robot == rid]
        hit, later = best_base_share(bases, best)
        row: dict[str, Any] = {"deliveries": dict(Counter(bases)), "reward": robot.reward,
                               "best_after_first": [hit, later]}
        recs = records.get(rid, [])
        if recs:
            holding = [r for r in recs if r["o"][0] == 0.0]
            carries = [r for r in holding if r["action"].startswith("approach_")
                       and r["action"] != "approach_object"]
            row["actions_holding"] = dict(Counter(r["action"] for r in holding))
            row["actions_empty"] = dict(Counter(r["action"] for r in recs if r["o"][0] != 0.0))
            failed = [r for r in carries if r["failed"]]
            row["carries"] = {"n": len(carries), "failed": len(failed),
                              "mean_s": float(np.mean([r["d"] for r in carries])) if carries else 0.0,
                              "why": dict(Counter(r.get("why") or "?" for r in failed)),
                              "robot_within_1m": sum((r.get("robot_near") or math.inf) < 1.0
                                                     for r in failed)}
            st = robot.controller.strategies[0].status()
            row.update({k: st[k] for k in ("regions", "splits", "merges", "rejected_splits",
                                           "explored_fraction", "experience")})
        mine = (imports or {}).get(rid)
        if mine:
            others = [(e.t, e.robot, e.base) for e in run.deliveries() if e.robot != rid]
            row["imports"] = {"episodes": len(mine),
                              "interactions": sum(len(m["actions"]) for m in mine),
                              "credited": credited(others, mine)}
        per[rid] = row
    return {"sim_seconds": run.sim_seconds, "best_base": best, "robots": per}
