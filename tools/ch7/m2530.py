"""Per seed: mean time per push over pushes 25-30 ((t30 - t24) / 6) from events.jsonl; count within X s.
usage: m2530.py RUNS/CONDITION [THRESHOLD]"""

import glob
import json
import sys

import numpy as np

thr = float(sys.argv[2]) if len(sys.argv) > 2 else 46.5
vals = {}
for ev in glob.glob(sys.argv[1] + "/seed-*/events.jsonl"):
    seed = int(ev.split("seed-")[1].split("/")[0])
    ts = []
    for line in open(ev):
        e = json.loads(line)
        e = e.get("event", e)
        if e.get("kind") == "delivered":
            ts.append(e["t"])
    vals[seed] = (ts[29] - ts[23]) / 6 if len(ts) >= 30 else float("nan")
v = np.array([vals[s] for s in sorted(vals)])
print(
    sys.argv[1],
    "n",
    len(v),
    f"mean {np.nanmean(v):.1f} median {np.nanmedian(v):.1f}",
    "within",
    int(np.sum(v <= thr)),
    " ".join("%d:%.0f" % (s, vals[s]) for s in sorted(vals)),
)
