"""What imitating robots recognised, from a run's knowledge checkpoints (§8.4.3, Figs. 8.7, 8.8).

Every imitating robot keeps a log of its last recognitions in `knowledge/<id>.json`
("imitation" -> "log"): the watched robot, the time span, the timeline of best-voted skills
(None where no skill explained the step) and the recognised traces. `logs` reads them; `plot`
draws the timelines of one demonstrator's stretch as the thesis' figures do, one row per
observer, a coloured bar per recognised skill and light grey where nothing was understood.
`recognition_lines` and `last_recognitions` are what `swarm imitation` prints and plots.
"""

from __future__ import annotations

import json
from pathlib import Path

from swarm.errors import SwarmError
from swarm.rundir import RunDir


def knowledge_sections(run_dir: Path, key: str) -> dict[str, object]:
    """`controller[key]` of every robot's knowledge checkpoint in the run that has it, by robot id."""
    rd = RunDir(run_dir)
    if not rd.knowledge_dir.is_dir():
        raise SwarmError(f"{run_dir}: no {rd.knowledge_dir.name}/ directory; give the run directory of a "
                         "`swarm up`")
    out = {}
    for f in rd.checkpoints():
        try:
            data = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise SwarmError(f"{f}: unreadable knowledge checkpoint ({e})") from None
        section = (data.get("controller") or {}).get(key)
        if section is not None:
            out[data.get("robot", f.stem)] = section
    return out


def logs(run_dir: Path) -> dict[str, list[dict]]:
    """Recognition logs per robot id, of every robot in the run that imitated."""
    return {r: list(s.get("log", [])) for r, s in knowledge_sections(run_dir, "imitation").items()}


def recognition_lines(entries: list[dict]) -> tuple[str, list[str]]:
    """What `swarm imitation` says of one observer's log: (how many recognitions, a line per
    recognition: the watched robot, the time span, how many traces, how many were imported and
    the timeline, "?" where no skill explained the step)."""
    lines = []
    for e in entries:
        seen = ", ".join(f"{a:.1f}-{b:.1f} {lab or '?'}" for a, b, lab in e["timeline"])
        lines.append(f"  {e['demonstrator']} {e['t_start']:.1f}-{e['t_end']:.1f} s, "
                     f"{len(e['traces'])} traces, {e['imported']} imported: {seen}")
    return f"{len(entries)} recognitions", lines


def last_recognitions(found: dict[str, list[dict]], demonstrator: str | None = None
                      ) -> tuple[str | None, dict[str, dict]]:
    """(the watched robot, observer id -> the last entry of its log about it) for `plot`; the
    watched robot is `demonstrator` or else the one of the newest recognition (None if no log
    holds any). Observers that never recognised it are left out."""
    newest = max((e for es in found.values() for e in es), key=lambda e: e["t_end"], default=None)
    who = demonstrator or (newest["demonstrator"] if newest else None)
    last = {rid: [e for e in es if e["demonstrator"] == who] for rid, es in found.items()}
    return who, {rid: es[-1] for rid, es in last.items() if es}


def plot(path: Path, entries: dict[str, dict], title: str) -> Path:
    """One row per observer (entries: observer id -> one log entry), Figs. 8.7/8.8 style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = sorted({lab for e in entries.values() for _, _, lab in e["timeline"] if lab})
    colours = {lab: plt.get_cmap("tab10")(i % 10) for i, lab in enumerate(labels)}
    fig, ax = plt.subplots(figsize=(8.0, 1.2 + 0.6 * len(entries)), dpi=90)
    for row, (_, e) in enumerate(sorted(entries.items())):
        for a, b, lab in e["timeline"]:
            ax.broken_barh([(a, max(b - a, 0.05))], (row - 0.35, 0.7),
                           color=colours[lab] if lab else "0.88")
    ax.set_yticks(range(len(entries)), sorted(entries))
    ax.set_xlabel("simulated time (s)")
    ax.set_title(title, fontsize=10)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[lab]) for lab in labels]
    handles.append(plt.Rectangle((0, 0), 1, 1, color="0.88"))
    ax.legend(handles, [*labels, "not understood"], fontsize=7, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
