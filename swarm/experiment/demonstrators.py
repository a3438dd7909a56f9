"""Whom the robots of a mixed group imitated, from an experiment's knowledge checkpoints (§9).

The point of choosing a demonstrator by affordance networks (Eq. 9.31) is that a robot imitates
robots built like itself. Every imitating robot counts the episodes it imported per
demonstrator (`knowledge/<id>.json`: "controller" -> "imitation" -> "counters" ->
"per_demonstrator"); robots with the same morphology (every field of `[robots.morphology]`
equal, from the condition's scenario) are "alike". Per run: the share of all imported episodes
that came from an alike robot, and, where the robot chose by affordances, the share of robots
whose last chosen imitatee is alike. Under random choice the expected share is the share of
alike robots among the others, given beside it.
"""

from __future__ import annotations

import json
from pathlib import Path

from swarm import config as cfgmod
from swarm.errors import SwarmError
from swarm.experiment.recognition import knowledge_sections
from swarm.experiment.runner import is_finished
from swarm.experiment.stats import Estimate, mean_ci
from swarm.rundir import RunDir, csv_text

KEYS = ("imported", "alike_imports", "alike_imitatees")


def bodies(sc: cfgmod.Scenario) -> dict[str, str]:
    """Each robot's morphology as a comparable key, by robot id."""
    return {r.id: json.dumps(cfgmod.to_dict(r.morphology), sort_keys=True) for r in sc.robots}


def chance(body: dict[str, str]) -> float:
    """Mean share of alike robots among the others: what random choice gives on average."""
    ids = list(body)
    if len(ids) < 2:
        return float("nan")
    return sum(sum(body[o] == body[r] for o in ids if o != r) / (len(ids) - 1) for r in ids) / len(ids)


def run_shares(run_dir: Path, body: dict[str, str]) -> dict[str, float]:
    """One run: imported episodes, the share from alike robots, and the share of robots whose
    last chosen imitatee (affordance choice only) is alike (NaN where there is none)."""
    counters = knowledge_sections(run_dir, "imitation")
    total = alike = 0
    for robot, section in counters.items():
        per = (section.get("counters") or {}).get("per_demonstrator") or {}
        for demo, n in per.items():
            total += int(n)
            alike += int(n) if body.get(demo) == body.get(robot) else 0
    chosen = [(r, (d or {}).get("imitatee")) for r, d in knowledge_sections(run_dir, "demonstrator").items()]
    chosen = [(r, who) for r, who in chosen if who is not None]
    return {"imported": float(total), "alike_imports": alike / total if total else float("nan"),
            "alike_imitatees": (sum(body.get(w) == body.get(r) for r, w in chosen) / len(chosen)
                                if chosen else float("nan"))}


def aggregate(out_dir: Path) -> dict:
    """Per condition of the experiment in `out_dir`: the run shares and their means with CIs."""
    rec_path = Path(out_dir) / "experiment.json"
    if not rec_path.exists():
        raise SwarmError(f"{out_dir} is not an experiment directory (no experiment.json)")
    rec = json.loads(rec_path.read_text())
    result: dict = {"name": rec["name"], "conditions": {}}
    for cond in rec["conditions"]:
        sc = cfgmod.load(Path(out_dir) / "scenarios" / f"{cond}.toml")
        if not any(r.imitation for r in sc.robots):
            continue
        body = bodies(sc)
        runs = []
        for rd in sorted((Path(out_dir) / "runs" / cond).glob("seed-*")):
            if RunDir(rd).knowledge_dir.is_dir() and is_finished(rd):
                runs.append({"seed": int(rd.name.split("-")[1]), **run_shares(rd, body)})
        result["conditions"][cond] = {
            "chance": chance(body), "runs": runs,
            "mean": {k: mean_ci([r[k] for r in runs]) for k in KEYS}}
    if not result["conditions"]:
        raise SwarmError(f"{out_dir}: no condition with imitating robots")
    return result


def report(result: dict, header: str = "") -> tuple[str, str]:
    """(demonstrators.md, demonstrators.csv)."""
    lines = [header] if header else []
    lines += ["Share of imported episodes that came from a robot with the same morphology, and of "
              "robots whose last chosen imitatee has it (mean [95 % CI] over runs; chance: what "
              "random choice gives).", "",
              "| condition | runs | imported episodes per run | from alike robots | alike imitatee "
              "| chance |",
              "|---|---|---|---|---|---|"]
    rows = [["condition", "seed", "imported", "alike_imports", "alike_imitatees"]]
    for cond, c in result["conditions"].items():
        m: dict[str, Estimate] = c["mean"]
        lines.append(f"| {cond} | {len(c['runs'])} | {m['imported'].text(3)} | "
                     f"{m['alike_imports'].text(2)} | {m['alike_imitatees'].text(2)} | {c['chance']:.2f} |")
        rows += [[cond, r["seed"], f"{r['imported']:g}", f"{r['alike_imports']:.4g}",
                  f"{r['alike_imitatees']:.4g}"] for r in c["runs"]]
    return "\n".join(lines) + "\n", csv_text(rows)
