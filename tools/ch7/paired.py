"""Seeds whose learned time per push over pushes 25-30 is within 1.5x of the same seed's manual one.
usage: paired.py MANUAL_RUNS_COND LEARNED_RUNS_COND"""

import glob
import json
import sys


def per(d):
    out = {}
    for ev in glob.glob(d + "/seed-*/events.jsonl"):
        seed = int(ev.split("seed-")[1].split("/")[0])
        ts = [e["t"] for e in map(json.loads, open(ev)) if e.get("kind") == "delivered"]
        out[seed] = (ts[29] - ts[23]) / 6 if len(ts) >= 30 else float("inf")
    return out


m, l = per(sys.argv[1]), per(sys.argv[2])
ok = [s for s in sorted(l) if s in m and l[s] <= 1.5 * m[s]]
print(sys.argv[2], "paired within 1.5x:", len(ok), "of", len(l), ok)
