"""Decompose the time between consecutive pushes of traced runs (trace.py output).

usage: analyse.py PREFIX [PREFIX ...] [--from K] [--to K]
"""

import csv
import json
import sys
from collections import Counter, defaultdict

import numpy as np

args = sys.argv[1:]
k0, k1 = 20, 30
if "--from" in args:
    i = args.index("--from")
    k0 = int(args[i + 1])
    del args[i : i + 2]
if "--to" in args:
    i = args.index("--to")
    k1 = int(args[i + 1])
    del args[i : i + 2]
DT = 0.1
FRONT, MOUTH = 0.22, 0.34


def short(name):
    """Short label of an action."""
    if name.startswith("approach_"):
        return name
    return (
        name.replace("decrease ", "")
        .replace("angle", "ang")
        .replace("distance", "dist")
        .replace("(object)", "(O)")
        .replace("(yellow)", "(Y)")
    )


def load(prefix):
    ev = [json.loads(l) for l in open(prefix + ".events.jsonl")]
    acts = [json.loads(l) for l in open(prefix + ".acts.jsonl")]
    ticks = list(csv.DictReader(open(prefix + ".ticks.csv")))
    return ev, acts, ticks


def fnum(x):
    return float(x) if x not in ("", None) else np.nan


def analyse(prefix):
    ev, acts, ticks = load(prefix)
    dl = [e["t"] for e in ev if e["kind"] == "delivered"]
    walls = [e["t"] for e in ev if e["kind"] == "respawned" and e["detail"].get("from_wall")]
    drops = [e["t"] for e in ev if e["kind"] == "dropped" and not e["detail"].get("delivered")]
    picks = [e["t"] for e in ev if e["kind"] == "picked"]
    T = np.array([float(r["t"]) for r in ticks])
    # the choice that started act i is acts[i-1]["choice_next"]
    for i, a in enumerate(acts):
        a["explored"] = acts[i - 1]["choice_next"].get("explored") if i else None
        a["t0"] = a["t"] - a["d"]
    rows = []
    for k in range(k0, min(k1, len(dl)) + 1):
        lo, hi = dl[k - 2] if k >= 2 else 0.0, dl[k - 1]
        sel = [r for r, t in zip(ticks, T) if lo < t <= hi]
        row = {"k": k, "dur": hi - lo}
        by_act = Counter()
        for r in sel:
            lab = short(r["action"]) if r["action"] else "(explore)"
            if r["state"].endswith(":done"):
                lab = "wait(sample)"
            by_act[lab] += DT
        row["by_act"] = by_act
        row["holding"] = DT * sum(r["gripper"] == "holding" for r in sel)
        ox = np.array([fnum(r["obj_x"]) for r in sel])
        oy = np.array([fnum(r["obj_y"]) for r in sel])
        held = np.array([r["gripper"] == "holding" for r in sel])
        front = (~held) & (ox >= FRONT) & (ox <= MOUTH + 0.06) & (np.abs(oy) < 0.15)
        row["obj_front_free"] = DT * float(np.nansum(front))
        row["wall"] = DT * sum(float(r["wall_t"]) > 0 for r in sel)
        row["still"] = DT * sum(abs(float(r["v"])) < 0.02 and abs(float(r["w"])) < 0.1 for r in sel)
        # first hold within the push: acquisition vs carry
        [float(r["t"]) for r in sel if r["gripper"] == "holding"]
        # the last grasp that led to the delivery
        last_pick = max([t for t in picks if lo < t <= hi], default=np.nan)
        row["carry"] = hi - last_pick if last_pick == last_pick else np.nan
        row["acquire"] = (last_pick - lo) if last_pick == last_pick else np.nan
        row["picks"] = sum(lo < t <= hi for t in picks)
        row["drops"] = sum(lo < t <= hi for t in drops)
        row["wall_resets"] = sum(lo < t <= hi for t in walls)
        A = [a for a in acts if lo < a["t"] <= hi]
        row["n_acts"] = len(A)
        row["n_fail"] = sum(a["failed"] for a in A)
        row["n_expl"] = sum(bool(a["explored"]) for a in A)
        row["t_expl"] = sum(a["d"] for a in A if a["explored"])
        outc = Counter()
        for a in A:
            run = a.get("run") or {}
            e = run.get("ended") or {}
            if a["failed"]:
                why = a.get("why") or (
                    "time" if e.get("timed_out") else "lost" if e and not e.get("known") else "abort"
                )
                outc[f"{short(a['action'])}:{why}"] += 1
            else:
                outc[f"{short(a['action'])}:ok"] += 1
        row["outcomes"] = outc
        row["acts"] = A
        rows.append(row)
    return rows, acts, dl


def approach_stats(acts, ticks_prefix, dl, lo_t):
    """Learned: each successful action with distance(object) in it, ended after lo_t: the
    object's distance at the end and whether a grasp followed within 3 s."""
    ev = [json.loads(l) for l in open(ticks_prefix + ".events.jsonl")]
    picks = np.array([e["t"] for e in ev if e["kind"] == "picked"])
    out = []
    for a in acts:
        if a["t"] <= lo_t or "distance(object)" not in a["action"] or a["failed"]:
            continue
        e = (a.get("run") or {}).get("ended") or {}
        d = e.get("obj_d")
        grabbed = bool(np.any((picks >= a["t"] - a["d"]) & (picks <= a["t"] + 0.05)))
        out.append(
            (
                a["action"],
                d,
                e.get("obj_a"),
                grabbed,
                a["d"],
                (a.get("run") or {}).get("levels"),
                a["next_name"],
            )
        )
    return out


if __name__ == "__main__":
    for prefix in args:
        rows, acts, dl = analyse(prefix)
        print(f"=== {prefix}: {len(dl)} pushes, pushes {k0}-{k1}")
        tot = defaultdict(float)
        cnt = Counter()
        for r in rows:
            print(
                f"push {r['k']:2d} dur {r['dur']:6.1f}  acquire {r['acquire']:6.1f} carry {r['carry']:5.1f} "
                f"hold {r['holding']:5.1f} wait {r['by_act'].get('wait(sample)', 0):4.1f} still {r['still']:5.1f} "
                f"wall {r['wall']:5.1f} frontfree {r['obj_front_free']:4.1f} picks {r['picks']} drops {r['drops']} "
                f"wallres {r['wall_resets']} acts {r['n_acts']} fail {r['n_fail']} expl {r['n_expl']} ({r['t_expl']:.1f}s)"
            )
            print(
                "      ",
                dict(sorted(((k, round(v, 1)) for k, v in r["by_act"].items()), key=lambda x: -x[1])),
            )
            print("      ", dict(r["outcomes"]))
            for key in (
                "dur",
                "acquire",
                "carry",
                "holding",
                "still",
                "wall",
                "obj_front_free",
                "picks",
                "drops",
                "wall_resets",
                "n_acts",
                "n_fail",
                "n_expl",
                "t_expl",
            ):
                tot[key] += r[key]
            for k, v in r["by_act"].items():
                tot["act:" + k] += v
            cnt.update(r["outcomes"])
        n = len(rows)
        print("MEAN per push:", {k: round(v / n, 1) for k, v in sorted(tot.items())})
        print("MEDIAN dur", np.median([r["dur"] for r in rows]))
        print("outcomes per push:", {k: round(v / n, 2) for k, v in cnt.most_common()})
        if "L" in prefix.split("/")[-1]:
            lo_t = dl[k0 - 2]
            st = approach_stats(acts, prefix, dl, lo_t)
            ds = [d for _, d, _, g, *_ in st if d is not None]
            print(
                f"object-distance successes after push {k0 - 1}: {len(st)}, grasp in them {sum(s[3] for s in st)}"
            )
            for s in st:
                print(
                    "   ",
                    short(s[0]),
                    "d_end",
                    None if s[1] is None else round(s[1], 3),
                    "ang",
                    None if s[2] is None else round(s[2], 3),
                    "grasped",
                    s[3],
                    "dur",
                    round(s[4], 1),
                    "levels",
                    None if s[5] is None else [round(x, 3) for x in s[5]],
                    "->",
                    short(s[6]),
                )
