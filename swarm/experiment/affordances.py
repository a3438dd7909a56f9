"""What robots found out about affordances, from a run's knowledge checkpoints (§9.4–9.6).

A robot that observes affordances (controller = "explorer", or demonstrator = "affordance")
keeps its affordance table in `knowledge/<id>.json` ("controller" -> "affordances"): for itself
and for every robot it watched, per object, T / F / untested-or-⊥ for each affordance, and how
often a test came out ⊥. `tables` reads them; `compare` learns, from one robot's table, the
affordance network of every robot in it (structural EM, §9.5) and that robot's D_AN to each
(Eq. 9.29) for several eta, as the thesis' Tab. 9.6 lists them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from swarm.affordance.distance import d_an, d_param, d_struct
from swarm.affordance.network import AffordanceNetwork, learn_network
from swarm.affordance.table import AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.recognition import knowledge_sections

ETAS = (0.1, 0.25, 0.5, 0.75, 0.9)
"""The eta values of Tab. 9.6."""


def tables(run_dir: Path) -> dict[str, AffordanceTable]:
    """The affordance table of every robot in the run that kept one."""
    return {r: AffordanceTable.from_dict(t) for r, t in knowledge_sections(run_dir, "affordances").items()}


def compare(table: AffordanceTable, me: str, etas: Sequence[float] = ETAS
            ) -> tuple[dict[str, AffordanceNetwork], dict[str, dict]]:
    """Networks of every robot in `table` and, for each other robot, D_struct, D_param and
    D_AN(eta) to `me`."""
    nets = {r: learn_network(table.affordances, table.rows(r)[1])[0] for r in table.robots()}
    if me not in nets:
        raise SwarmError(f"{me!r} has no rows of its own in its table; robots in it: {', '.join(nets)}")
    out = {}
    for r, net in nets.items():
        if r == me:
            continue
        out[r] = {"d_struct": d_struct(nets[me], net), "d_param": d_param(nets[me], net),
                  "d_an": {float(e): d_an(nets[me], net, e) for e in etas}}
    return nets, out


def describe(net: AffordanceNetwork) -> list[str]:
    """One line per affordance: its parents and P(T | parents) per event combination."""
    lines = []
    for n in net.names:
        pa = net.parents.get(n, ())
        probs = " ".join(f"{p:.2f}" for p in net.p_true[n])
        lines.append(f"{n} | {', '.join(pa) or '-'}: {probs}")
    return lines


TAB_9_6 = {0.1: (0.41, 3.45), 0.25: (0.34, 3.53), 0.5: (0.23, 3.69), 0.75: (0.11, 3.85), 0.9: (0.045, 3.94)}
"""The thesis' D_AN(R1, R2) and D_AN(R1, R3) per eta (Tab. 9.6)."""


def aggregate(out_dir: Path, robot: str, etas: Sequence[float] = ETAS) -> dict:
    """Per finished run of an experiment directory (runs/<condition>/seed-N), `robot`'s distances
    to every robot in its table; and their means with 95 % intervals over the seeds."""
    from swarm.experiment.stats import mean_ci

    runs = sorted(p for p in (Path(out_dir) / "runs").glob("*/seed-*") if (p / "knowledge").is_dir())
    if not runs:
        raise SwarmError(f"{out_dir}: no finished runs (runs/<condition>/seed-N/knowledge)")
    per_run = []
    for rd in runs:
        found = tables(rd)
        if robot not in found:
            continue
        _, dist = compare(found[robot], robot, etas)
        per_run.append({"condition": rd.parent.name, "seed": int(rd.name.split("-")[1]), "distances": dist})
    others = sorted({r for pr in per_run for r in pr["distances"]})
    summary = {}
    for r in others:
        rows = [pr["distances"][r] for pr in per_run if r in pr["distances"]]
        summary[r] = {"d_struct": mean_ci([x["d_struct"] for x in rows]),
                      "d_param": mean_ci([x["d_param"] for x in rows]),
                      "d_an": {e: mean_ci([x["d_an"][float(e)] for x in rows]) for e in etas}}
    nearer = {}
    if len(others) >= 2:
        for e in etas:
            wins = [pr for pr in per_run if all(o in pr["distances"] for o in others[:2])]
            nearer[e] = sum(pr["distances"][others[0]]["d_an"][float(e)]
                            < pr["distances"][others[1]]["d_an"][float(e)] for pr in wins), len(wins)
    return {"robot": robot, "runs": per_run, "summary": summary, "nearer": nearer, "etas": list(etas)}


def report(result: dict, header: str = "") -> tuple[str, str]:
    """(report.md, distances.csv) of `aggregate`'s result, beside Tab. 9.6 when it has two others."""
    me, summary, etas = result["robot"], result["summary"], result["etas"]
    others = sorted(summary)
    lines = [header] if header else []
    lines += [f"Distances of {me}'s affordance network to the others' (D_AN, Eq. 9.29), learned from "
              f"{me}'s own table, over {len(result['runs'])} runs; means with 95 % Student-t intervals.", ""]
    cols = " | ".join(f"D({me}, {r})" for r in others)
    thesis = len(others) == 2
    lines += [f"| eta | {cols} |" + (" thesis D(R1, R2) | thesis D(R1, R3) |" if thesis else "")
              + (f" runs with D({me}, {others[0]}) < D({me}, {others[1]}) |" if thesis else ""),
              "|---|" + "---|" * len(others) + ("---|---|---|" if thesis else "")]
    for e in etas:
        cells = " | ".join(summary[r]["d_an"][e].text(3) for r in others)
        row = f"| {e:g} | {cells} |"
        if thesis:
            t = TAB_9_6.get(float(e), (float("nan"), float("nan")))
            k, n = result["nearer"][e]
            row += f" {t[0]:g} | {t[1]:g} | {k} of {n} |"
        lines.append(row)
    lines += ["", "| component | " + cols + " |", "|---|" + "---|" * len(others)]
    for comp in ("d_struct", "d_param"):
        lines.append(f"| {comp} | " + " | ".join(summary[r][comp].text(3) for r in others) + " |")
    csv = ["condition,seed,robot,d_struct,d_param," + ",".join(f"d_an_{e:g}" for e in etas)]
    for pr in result["runs"]:
        for r, d in sorted(pr["distances"].items()):
            csv.append(f"{pr['condition']},{pr['seed']},{r},{d['d_struct']},{d['d_param']:.6g},"
                       + ",".join(f"{d['d_an'][float(e)]:.6g}" for e in etas))
    return "\n".join(lines) + "\n", "\n".join(csv) + "\n"
