"""Runs of an earlier report, rebuilt from its `runs.csv` and `episodes.csv` (pure: files in, runs out).

A report directory under `docs/results/` keeps the per-episode table and the per-run table of
every finished run, but not the run directories (events, status, checkpoints: too large to
commit, and lost with the machine that made them). `swarm experiment report DIR --archive OLD`
counts OLD's finished runs beside DIR's own, for the (condition, seed) pairs DIR has not run, so
an experiment of many seeds can be completed over several sessions or machines, and its report
pools them all.

What a CSV row gives back exactly: every episode (robot, index, start, end, base, reward,
grasps lost, late commands, and the robot's last status before the delivery), so every
per-episode curve and every total computed from episodes (reward per robot-second, base
shares, G(X), the share of the best base after the first visit, the first ten deliveries)
comes out as from the run directory. The run's length, wall time and late commands are in
runs.csv. What a run directory gives and these tables may not:

- the robots' status at the very end (experience, regions, merges, imported interactions):
  runs.csv has it since 2026-12-24 (`final_*` columns); for an older table it is each robot's
  last status before its last delivery, the mean over robots (`approximate_finals` says so);
- robots that never delivered: runs.csv names the run's robots since 2026-12-24; an older
  table only knows the robots with an episode (reward per robot-second then divides by them);
- the checkpoints and status files that the skill-map and model plots draw from: archived runs
  are not in those two plots.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from swarm.errors import ConfigError
from swarm.experiment.metrics import STATUS_KEYS, Episode

EPISODE_COLUMNS = ("condition", "seed", "robot", "episode", "start", "end", "duration", "base",
                   "reward", "reward_rate", "drops", "late")
"""The fixed columns of episodes.csv; the robot's status keys follow (one may repeat a name)."""
FINAL_COLUMNS = tuple(f"final_{k}" for k in STATUS_KEYS)


@dataclass
class ArchivedRun:
    """One finished run as an earlier report's tables hold it."""

    condition: str
    seed: int
    episodes: list[Episode]
    robots: list[str]
    summary: dict
    """What report needs of a run's summary.json: sim_seconds, wall_seconds, rtf, engine,
    late_commands.total, restarts, deliveries.per_robot."""
    finals: dict[str, float]
    approximate_finals: bool
    code: str
    """The commit (first ten hex digits) the run was made with, or "unknown"."""
    capped: bool | None = None
    """Whether the time cap ended the run before its stop rule (None: the table does not say)."""
    holding_separation: float = math.nan
    """`metrics.holding_separation` at the end (runs.csv since 2026-12-25; nan before)."""


def _float(s: str) -> float:
    return float(s) if s not in ("", None) else math.nan


def load(directory: Path) -> tuple[dict, dict[tuple[str, int], ArchivedRun]]:
    """(the archive's experiment.json, its finished runs by (condition, seed)).

    ConfigError, naming the file, if the directory lacks one of its tables or a row is broken."""
    rec_path, runs_path, eps_path = (directory / "experiment.json", directory / "runs.csv",
                                     directory / "episodes.csv")
    for p in (rec_path, runs_path, eps_path):
        if not p.exists():
            raise ConfigError(f"archive {directory}: no {p.name} (an archive is a report "
                              "directory of `swarm experiment report`)")
    rec = json.loads(rec_path.read_text())
    code = (rec.get("code") or {}).get("commit", "unknown")[:10]
    episodes: dict[tuple[str, int], list[Episode]] = {}
    with open(eps_path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if header is None or tuple(header[:len(EPISODE_COLUMNS)]) != EPISODE_COLUMNS:
            raise ConfigError(f"{eps_path}: not an episodes table (its first columns must be "
                              f"{', '.join(EPISODE_COLUMNS)})")
        extra_names = header[len(EPISODE_COLUMNS):]
        for line, row in enumerate(rows, start=2):
            try:
                cond, seed = row[0], int(row[1])
                extra = {name: float(v) for name, v in zip(extra_names, row[len(EPISODE_COLUMNS):])
                         if v != ""}
                ep = Episode(robot=row[2], index=int(row[3]), start=float(row[4]),
                             end=float(row[5]), base=row[7], reward=float(row[8]),
                             drops=int(float(row[10])), late=int(float(row[11])), extra=extra)
            except (ValueError, IndexError) as e:
                raise ConfigError(f"{eps_path}, line {line}: {e}") from None
            episodes.setdefault((cond, seed), []).append(ep)
    runs: dict[tuple[str, int], ArchivedRun] = {}
    with open(runs_path, newline="") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            if row.get("status") != "finished":
                continue
            try:
                key = (row["condition"], int(row["seed"]))
                eps = episodes.get(key, [])  # in the order the report wrote them: time order
                robots = (row["robots"].split() if row.get("robots")
                          else sorted({e.robot for e in eps}))
                finals, approximate = _finals(row, eps, robots)
                per_robot = {r: sum(e.robot == r for e in eps) for r in robots}
                summary = {"sim_seconds": float(row["sim_seconds"]),
                           "wall_seconds": float(row["wall_seconds"]), "rtf": float(row["rtf"]),
                           "engine": row.get("engine") or "archived",
                           "late_commands": {"total": int(float(row["late_commands"] or 0))},
                           "restarts": {"total": int(float(row["restarts"] or 0))},
                           "deliveries": {"per_robot": per_robot}}
            except (KeyError, ValueError) as e:
                raise ConfigError(f"{runs_path}, line {line}: {e}") from None
            capped = row.get("capped")
            runs[key] = ArchivedRun(key[0], key[1], eps, robots, summary, finals, approximate,
                                    row.get("code") or code,
                                    bool(int(capped)) if capped not in (None, "") else None,
                                    _float(row.get("holding_separation", "")))
    return rec, runs


def _finals(row: dict, eps: list[Episode], robots: list[str]) -> tuple[dict[str, float], bool]:
    """The status at the end, from runs.csv, or else each robot's last status of its episodes."""
    if all(row.get(c) not in (None, "") for c in FINAL_COLUMNS):
        return {k: float(row[f"final_{k}"]) for k in STATUS_KEYS}, False
    out = {}
    for key in STATUS_KEYS:
        last = {}
        for e in eps:  # in time order: the last one wins
            if key in e.extra:
                last[e.robot] = e.extra[key]
        out[key] = sum(last.values()) / len(last) if last else math.nan
    return out, True


def check_compatible(rec: dict, archive_rec: dict, directory: Path) -> None:
    """ConfigError unless the archive is the same experiment with the same conditions."""
    if archive_rec.get("name") != rec.get("name"):
        raise ConfigError(f"archive {directory}: experiment {archive_rec.get('name')!r}, "
                          f"not {rec.get('name')!r}")
    for cond, overrides in rec["conditions"].items():
        theirs = archive_rec.get("conditions", {}).get(cond)
        if theirs is not None and theirs != overrides:
            raise ConfigError(f"archive {directory}: condition {cond!r} has other overrides "
                              f"({json.dumps(theirs)} against {json.dumps(overrides)})")
    for key in ("episodes", "sim_seconds", "max_sim_seconds", "until_explored"):
        if archive_rec.get(key) != rec.get(key):
            raise ConfigError(f"archive {directory}: stop rule {key} = "
                              f"{archive_rec.get(key)!r}, not {rec.get(key)!r}")
