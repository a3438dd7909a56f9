"""What robots found out about affordances, from a run's knowledge checkpoints (§9.4–9.6).

A robot that observes affordances (controller = "explorer", or demonstrator = "affordance")
keeps its affordance table in `knowledge/<id>.json` ("controller" -> "affordances"): for itself
and for every robot it watched, per object, T / F / untested-or-⊥ for each affordance, and how
often a test came out ⊥. `tables` reads them; `compare` learns, from one robot's table, the
affordance network of every robot in it (structural EM, §9.5) and that robot's D_AN to each
(Eq. 9.29) for several eta, as the thesis' Tab. 9.6 lists them; `table_lines` is what
`swarm affordances` prints of one robot's table.

Which rows a compared pair's networks are learned from is `objects` (swarm/affordance/distance.py
says why): "shared" (the default), both networks on the objects both robots were seen exploring;
"own", each on all of its robot's rows. The networks `compare` returns per robot (what Figs.
9.13-9.15 draw: "the affordance networks, which robot R_1 has built for all robots") are always
learned from all of that robot's rows; the report lists their edges so that they can be held
against the figures (the text copy of the thesis has the figures' captions, not their graphs).

Tab. 9.6 prints only D_AN. D_AN is linear in eta (Eq. 9.29), so the thesis' D_struct and D_param
follow from its five rows by least squares (`thesis_components`: D_struct(R1, R2) = 0.00,
D_param = 0.46; D_struct(R1, R3) = 4.00, D_param = 3.38); the report gives them as derived.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from swarm.affordance.distance import READINGS, compared_objects, d_an, d_param, d_struct
from swarm.affordance.network import AffordanceNetwork, learn_network
from swarm.affordance.table import AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.recognition import knowledge_sections
from swarm.rundir import RunDir, csv_text

ETAS = (0.1, 0.25, 0.5, 0.75, 0.9)
"""The eta values of Tab. 9.6."""


def tables(run_dir: Path) -> dict[str, AffordanceTable]:
    """The affordance table of every robot in the run that kept one."""
    return {r: AffordanceTable.from_dict(t) for r, t in knowledge_sections(run_dir, "affordances").items()}


def edges(net: AffordanceNetwork) -> list[str]:
    """The network's edges as "parent>child", sorted."""
    return sorted(f"{u}>{v}" for u, v in net.edges)


def compare(table: AffordanceTable, me: str, etas: Sequence[float] = ETAS, objects: str = "shared"
            ) -> tuple[dict[str, AffordanceNetwork], dict[str, dict]]:
    """Networks of every robot in `table` from all its rows and, for each other robot, D_struct,
    D_param and D_AN(eta) to `me` with both networks learned on `objects` (module docstring),
    how many objects each of the two was learned on, how many objects both were seen exploring
    (whatever `objects`) and the two networks' edges. A robot that shares no object with `me`
    (with "shared") has nan distances."""
    if objects not in READINGS:
        raise SwarmError(f"objects must be one of {', '.join(READINGS)}, got {objects!r}")
    nets = {r: learn_network(table.affordances, table.rows(r)[1])[0] for r in table.robots()}
    if me not in nets:
        raise SwarmError(f"{me!r} has no rows of its own in its table; robots in it: {', '.join(nets)}")
    out = {}
    for r in nets:
        if r == me:
            continue
        mine, theirs = compared_objects(table, me, r, objects)
        shared = len(compared_objects(table, me, r, "shared")[0])
        if not mine or not theirs:
            nan = float("nan")
            out[r] = {"d_struct": nan, "d_param": nan, "d_an": {float(e): nan for e in etas},
                      "objects": (len(mine), len(theirs)), "shared": shared, "edges": ([], [])}
            continue
        a = learn_network(table.affordances, table.rows(me, mine)[1])[0]
        b = learn_network(table.affordances, table.rows(r, theirs)[1])[0]
        out[r] = {"d_struct": float(d_struct(a, b)), "d_param": d_param(a, b),
                  "d_an": {float(e): d_an(a, b, e) for e in etas},
                  "objects": (len(mine), len(theirs)), "shared": shared, "edges": (edges(a), edges(b))}
    return nets, out


def describe(net: AffordanceNetwork) -> list[str]:
    """One line per affordance: its parents and P(T | parents) per event combination."""
    lines = []
    for n in net.names:
        pa = net.parents.get(n, ())
        probs = " ".join(f"{p:.2f}" for p in net.p_true[n])
        lines.append(f"{n} | {', '.join(pa) or '-'}: {probs}")
    return lines


def table_lines(table: AffordanceTable, me: str, etas: Sequence[float] = ETAS, objects: str = "shared"
                ) -> tuple[str, list[str], dict[str, dict] | None]:
    """What `swarm affordances` says of `me`'s table: (the robots in it, the lines to print under
    that, `compare`'s distances). The lines give per robot in the table how many objects it was
    seen exploring, how many of them are rows and how many tests came out unknown; then, if `me`
    has rows of its own, the network of every robot (`describe`) and `me`'s distances to each
    other robot; the distances are None if it has none."""
    lines = []
    for r in table.robots():
        ids, _ = table.rows(r)
        unknown = sum(table.unknown(r).values())
        lines.append(f"  {r}: {table.explored(r)} objects explored, {len(ids)} in the table, "
                     f"{unknown} tests unknown")
    head = f"robots in its table: {', '.join(table.robots())}"
    if me not in table.robots():
        return head, lines, None
    nets, dist = compare(table, me, etas, objects)
    for r, net in nets.items():
        lines.append(f"  network of {r}:")
        lines += [f"    {line}" for line in describe(net)]
    for r, d in dist.items():
        cells = "  ".join(f"eta {e:g}: {v:.3f}" for e, v in d["d_an"].items())
        lines.append(f"  D({me}, {r}) on {d['objects'][0]} / {d['objects'][1]} objects ({objects}): "
                     f"D_struct {d['d_struct']:g}, D_param {d['d_param']:.3f}; {cells}")
    return head, lines, dist


TAB_9_6 = {0.1: (0.41, 3.45), 0.25: (0.34, 3.53), 0.5: (0.23, 3.69), 0.75: (0.11, 3.85), 0.9: (0.045, 3.94)}
"""The thesis' D_AN(R1, R2) and D_AN(R1, R3) per eta (Tab. 9.6)."""


def thesis_components() -> tuple[tuple[float, float], tuple[float, float]]:
    """((D_struct, D_param) of R1-R2, the same of R1-R3) that Tab. 9.6's D_AN imply: the least
    squares line D_AN = D_param + eta (D_struct - D_param) through its five rows (Eq. 9.29)."""
    etas = np.array(sorted(TAB_9_6))
    out = []
    for col in (0, 1):
        slope, param = np.polyfit(etas, [TAB_9_6[e][col] for e in etas], 1)
        out.append((float(param + slope), float(param)))
    return out[0], out[1]


def aggregate(out_dir: Path, robot: str, etas: Sequence[float] = ETAS, objects: str = "shared") -> dict:
    """Per finished run of an experiment directory (runs/<condition>/seed-N), `robot`'s distances
    to every robot in its table, the rows its table holds of each robot and the edges of each
    robot's network; means with 95 % intervals over the seeds, and how often each edge came out."""
    from swarm.experiment.stats import mean_ci

    runs = sorted(p for p in (Path(out_dir) / "runs").glob("*/seed-*") if RunDir(p).knowledge_dir.is_dir())
    if not runs:
        raise SwarmError(f"{out_dir}: no finished runs (runs/<condition>/seed-N/knowledge)")
    per_run = []
    for rd in runs:
        found = tables(rd)
        if robot not in found:
            continue
        table = found[robot]
        nets, dist = compare(table, robot, etas, objects)
        per_run.append({"condition": rd.parent.name, "seed": int(rd.name.split("-")[1]), "distances": dist,
                        "rows": {r: len(table.rows(r)[0]) for r in table.robots()},
                        "edges": {r: edges(n) for r, n in nets.items()}})
    others = sorted({r for pr in per_run for r in pr["distances"]})
    summary = {}
    for r in others:
        rows = [pr["distances"][r] for pr in per_run if r in pr["distances"]]
        summary[r] = {"d_struct": mean_ci([x["d_struct"] for x in rows]),
                      "d_param": mean_ci([x["d_param"] for x in rows]),
                      "d_an": {e: mean_ci([x["d_an"][float(e)] for x in rows]) for e in etas},
                      "shared": mean_ci([x["shared"] for x in rows])}
    robots = sorted({r for pr in per_run for r in pr["rows"]})
    sizes = {r: [pr["rows"].get(r, 0) for pr in per_run] for r in robots}
    tally = {r: Counter(e for pr in per_run for e in pr["edges"].get(r, [])) for r in robots}
    nearer = {}
    if len(others) >= 2:
        for e in etas:
            wins = [pr for pr in per_run if all(o in pr["distances"] for o in others[:2])]
            nearer[e] = sum(pr["distances"][others[0]]["d_an"][float(e)]
                            < pr["distances"][others[1]]["d_an"][float(e)] for pr in wins), len(wins)
    return {"robot": robot, "runs": per_run, "summary": summary, "nearer": nearer, "etas": list(etas),
            "objects": objects, "sizes": sizes, "edges": tally}


def _two(x: float) -> str:
    return f"{round(x, 2) + 0.0:.2f}"  # + 0.0: no "-0.00"


def _reading(objects: str) -> str:
    return ("both networks of a pair learned on the objects both robots were seen exploring"
            if objects == "shared" else "each network learned on all of its robot's rows")


def report(result: dict, header: str = "") -> tuple[str, str]:
    """(affordances.md, affordances.csv) of `aggregate`'s result: Tab. 9.6 (D_struct, D_param and
    D_AN per eta beside the thesis' when there are two others), the rows of every robot's table
    and the edges of every robot's network."""
    me, summary, etas = result["robot"], result["summary"], result["etas"]
    objects = result.get("objects", "shared")
    others = sorted(summary)
    n_runs = len(result["runs"])
    lines = [header] if header else []
    lines += [f"Distances of {me}'s affordance network to the others' (D_AN, Eq. 9.29), learned from "
              f"{me}'s own table over {n_runs} runs, {_reading(objects)} (`--objects {objects}`); means "
              "with 95 % Student-t intervals.", ""]
    thesis = len(others) == 2
    derived = thesis_components() if thesis else None
    head = " thesis D_struct* | thesis D_param* | thesis D_AN |" if thesis else ""
    lines += ["## Tab. 9.6", "", "| eta | pair | D_struct | D_param | D_AN |" + head,
              "|---|---|---|---|---|" + ("---|---|---|" if thesis else "")]
    for e in etas:
        for i, r in enumerate(others):
            s = summary[r]
            row = (f"| {e:g} | {me}, {r} | {s['d_struct'].text(3)} | {s['d_param'].text(3)} | "
                   f"{s['d_an'][e].text(3)} |")
            if thesis:
                t = TAB_9_6.get(float(e), (float("nan"), float("nan")))[i]
                row += f" {_two(derived[i][0])} | {_two(derived[i][1])} | {t:g} |"
            lines.append(row)
    if thesis:
        lines += ["", f"Thesis pairs: R1, R2 beside {me}, {others[0]} and R1, R3 beside {me}, {others[1]}. "
                  "\\* Tab. 9.6 prints only D_AN; its D_struct and D_param are the least squares fit "
                  "of D_AN = D_param + eta (D_struct - D_param) to its five rows.", "",
                  f"| eta | runs with D({me}, {others[0]}) < D({me}, {others[1]}) |", "|---|---|"]
        for e in etas:
            k, n = result["nearer"][e]
            lines.append(f"| {e:g} | {k} of {n} |")
    sizes = result.get("sizes", {})
    if sizes:
        lines += ["", f"## Rows in {me}'s table", "",
                  "Objects with at least one definite result (T or F) for each robot, per run (mean, "
                  f"min-max); for the others also how many of them {me}, too, was seen exploring.", "",
                  "| robot | rows | min-max | shared with " + me + " |", "|---|---|---|---|"]
        from swarm.experiment.stats import mean_ci

        for r, v in sizes.items():
            shared = summary[r]["shared"].text(3) if r in summary else "-"
            lines.append(f"| {r} | {mean_ci(v).text(3)} | {min(v)}-{max(v)} | {shared} |")
    tally = result.get("edges", {})
    if tally:
        lines += ["", "## Learned structures", "",
                  f"Edges of each robot's network as {me} learned it from all of that robot's rows "
                  "(structural EM, BIC), in how many runs each came out; to hold against Figs. "
                  "9.13-9.15.", "", "| robot | edges (runs of " + str(n_runs) + ") | runs without edges |",
                  "|---|---|---|"]
        for r, count in tally.items():
            none = sum(1 for pr in result["runs"] if r in pr["edges"] and not pr["edges"][r])
            cells = ", ".join(f"{e.replace('>', ' → ')} ({k})" for e, k in count.most_common()) or "none"
            lines.append(f"| {r} | {cells} | {none} |")
    csv_rows = [["condition", "seed", "robot", "objects", "rows_me", "rows_other", "shared", "d_struct",
                 "d_param", *(f"d_an_{e:g}" for e in etas), "edges_me", "edges_other"]]
    for pr in result["runs"]:
        for r, d in sorted(pr["distances"].items()):
            rows = pr.get("rows", {})
            em, eo = pr.get("edges", {}).get(me, []), pr.get("edges", {}).get(r, [])
            csv_rows.append([pr["condition"], pr["seed"], r, objects, rows.get(me, ""), rows.get(r, ""),
                             d["shared"], f"{d['d_struct']:.6g}", f"{d['d_param']:.6g}",
                             *(f"{d['d_an'][float(e)]:.6g}" for e in etas), ";".join(em), ";".join(eo)])
    return "\n".join(lines) + "\n", csv_text(csv_rows)
