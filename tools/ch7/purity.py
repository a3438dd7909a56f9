"""Share of a learner's experience in regions at least 90 % holding or 90 % not (held_observation
zero: d_O == 0 while holding). usage: purity.py RUNS_DIR/CONDITION"""

import glob
import json
import sys

import numpy as np

for cond in sys.argv[1:]:
    shares, nreg = [], []
    for k in sorted(
        glob.glob(cond + "/seed-*/knowledge/r1.json"), key=lambda p: int(p.split("seed-")[1].split("/")[0])
    ):
        s = json.load(open(k))["controller"]["strategies"][0]
        obs = np.asarray(s["experience"]["observations"], float).reshape(-1, s["obs_dim"])
        lab = np.asarray(s["labels"])
        obs = obs[: len(lab)]
        hold = obs[:, 2] == 0.0
        pure = 0
        for r in np.unique(lab):
            m = lab == r
            f = hold[m].mean()
            if f >= 0.9 or f <= 0.1:
                pure += m.sum()
        shares.append(pure / len(lab))
        nreg.append(len(np.unique(lab)))
    print(cond, f"median pure share {np.median(shares):.2f}", [round(x, 2) for x in shares], "regions", nreg)
