"""§9.7.3's robustness experiment, replayed on affordances measured in physics (Fig. 9.16).

The thesis: the imitator R1 starts with no affordance data of its own while the demonstrators
R2-R4 have explored; in each of 35 episodes R1 tests one affordance it has not tested yet on an
object, learns its network, chooses a demonstrator (Eq. 9.31, eta = 0.5), imitates it "and
immediately applies the imitated behavior sequence"; the failure signals while doing so measure
the choice, relative to the first episode, for 0, 10, 20 and 35 % of the data unknown, and
against choosing at random.

Ours, the closest we have: the affordances are measured in physics — a run of
configs/ch9_robustness.toml in which every robot explores every object and R1 watches the
others, so R1's table holds, for each robot, what each object offered it (T / F). The episodes
are then replayed on that table instead of in the world:
- R1's own results are revealed one (object, affordance) per episode, in random order;
- the demonstrators' rows are what R1 saw of them, fixed (the thesis' fixed AN_2-4);
- a fraction `unknown` of all known values is set to ⊥ (drawn once per replay, as the thesis
  "set to ⊥" its collected data);
- the imitated behaviour is what the chosen demonstrator was seen doing successfully: every
  (object, affordance) that is T in its row; applying it on R1's body fails where R1's own
  measured result is F (a failure signal). Where R1's result is unknown the step is not counted;
  the measure is the failure rate, failures per imitated step (Fig. 9.16 shows rates).
So the failures are those R1 would meet doing what its demonstrator can do, on its own
morphology as physics measured it — not a re-run of the behaviour in the world (that would need
skills that imitate object manipulation, which §8's imitation of strategies does not give).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from swarm.affordance.cluster import cluster_objects, object_features
from swarm.affordance.distance import choose_imitatee, d_an, d_clustered
from swarm.affordance.network import learn_network
from swarm.affordance.table import AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.affordances import tables
from swarm.experiment.stats import mean_ci
from swarm.protocol import SeenObject

FRACTIONS = (0.0, 0.1, 0.2, 0.35)
"""The unknown fractions of Fig. 9.16."""


def _masked(rows: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    out = rows.copy()
    known = ~np.isnan(out)
    out[known & (rng.random(out.shape) < fraction)] = np.nan
    return out


def failures(demo_rows: np.ndarray, own_truth: np.ndarray) -> int:
    """Failure signals of applying the demonstrator's successful behaviour on one's own body."""
    return int(((demo_rows == 1.0) & (own_truth == 0.0)).sum())


def failure_rate(demo_rows: np.ndarray, own_truth: np.ndarray) -> float:
    """Failures per imitated step: of the demonstrator's successes on objects whose outcome for
    one's own body is known, the fraction that fail (Fig. 9.16 plots failure *rates*: a robot
    that can do little would otherwise look like the best demonstrator)."""
    tried = (demo_rows == 1.0) & ~np.isnan(own_truth)
    n = int(tried.sum())
    return failures(demo_rows, own_truth) / n if n else float("nan")


def replay(table: AffordanceTable, me: str, episodes: int = 35, unknown: float = 0.0,
           rng: np.random.Generator | None = None, eta: float = 0.5, random_choice: bool = False,
           clusters: Sequence[Sequence[int]] | None = None) -> list[float]:
    """Failure rate per episode of one replay (module docstring); with `clusters` (object ids
    per cluster) one network per cluster and the cluster-weighted distance (Eq. 9.32)."""
    rng = rng or np.random.default_rng(0)
    ids, truth = table.rows(me)
    if not ids:
        raise SwarmError(f"{me!r} has no results of its own in its table")
    demos = {}
    for r in table.robots():
        if r != me:
            theirs, rows = table.rows(r, ids)
            full = np.full_like(truth, np.nan)  # objects it was not seen exploring: unknown
            full[[ids.index(o) for o in theirs]] = rows
            demos[r] = _masked(full, unknown, rng)
    if not demos:
        raise SwarmError(f"{me!r} saw no other robot explore its objects")
    groups = [list(range(len(ids)))] if clusters is None else [
        [ids.index(o) for o in c if o in ids] for c in clusters]
    nets = {r: [learn_network(table.affordances, rows[g])[0] for g in groups] for r, rows in demos.items()}
    sizes = {r: [int((~np.isnan(rows[g])).any(axis=1).sum()) for g in groups] for r, rows in demos.items()}
    visible = _masked(truth, unknown, rng)
    order = [tuple(ij) for ij in np.argwhere(~np.isnan(truth))]
    rng.shuffle(order)
    own = np.full_like(truth, np.nan)
    out = []
    for ep in range(episodes):
        if ep < len(order):
            i, j = order[ep]
            own[i, j] = visible[i, j]
        if random_choice:
            pool = sorted(demos)
            choice = pool[int(rng.integers(len(pool)))]
        else:
            mine, mine_sizes = [], []
            for g in groups:
                rows = own[g]
                rows = rows[~np.isnan(rows).all(axis=1)]
                mine.append(learn_network(table.affordances, rows)[0])
                mine_sizes.append(len(rows))
            if len(groups) == 1:
                dist = {r: d_an(mine[0], net[0], eta) for r, net in nets.items()}
            else:
                dist = {r: d_clustered(mine, net, mine_sizes, sizes[r], eta) for r, net in nets.items()}
            choice = choose_imitatee(me, dist) or sorted(demos)[int(rng.integers(len(demos)))]
        out.append(failure_rate(demos[choice], truth))
    return out


def object_clusters(run_dir: Path, me: str) -> list[list[int]] | None:
    """§9.7.4's clusters of the objects `me` saw (their properties in its knowledge), or None."""
    import json

    f = Path(run_dir) / "knowledge" / f"{me}.json"
    objs = ((json.loads(f.read_text()).get("controller") or {}).get("objects")) if f.exists() else None
    if not objs:
        return None
    seen = [SeenObject(o["id"], o["shape"], o["width"], o["height"], o["mass"], o["friction"], 0, 0, 0, 0)
            for o in objs]
    labels = cluster_objects(object_features(seen))
    return [[o.id for o, lab in zip(seen, labels) if lab == c] for c in sorted(set(labels.tolist()))]


def experiment(run_dirs: Sequence[Path], me: str, episodes: int = 35,
               fractions: Sequence[float] = FRACTIONS, repeats: int = 10, seed: int = 0,
               clustered: bool = False) -> dict:
    """Failures per episode relative to the mean of episode 1, for each unknown fraction and for
    random choice, over `repeats` replays of each run's table; with
    `clustered` also the clustered choice (§9.7.4, Fig. 9.17) at the first fraction."""
    found = [(rd, tables(rd).get(me)) for rd in run_dirs]
    found = [(rd, t) for rd, t in found if t is not None]
    if not found:
        raise SwarmError(f"no run has an affordance table of {me!r}")
    ss = np.random.SeedSequence(seed)
    curves: dict[str, list[list[float]]] = {}
    conditions = [*((f"{f:.0%} unknown", f, False, False) for f in fractions), ("random", 0.0, True, False)]
    if clustered:
        conditions.append((f"clustered, {fractions[0]:.0%} unknown", fractions[0], False, True))
    for label, frac, rand, clus in conditions:
        runs = []
        for rd, t in found:
            groups = object_clusters(rd, me) if clus else None
            for child in ss.spawn(repeats):
                runs.append(replay(t, me, episodes, frac, np.random.default_rng(child), random_choice=rand,
                                   clusters=groups))
        curves[label] = runs
    # relative to the first episode's mean failures, over all replays of a condition (a replay
    # that happens to start with a good choice has 0 failures and no ratio of its own)
    summary, absolute = {}, {}
    for label, runs in curves.items():
        first = float(np.nanmean([r[0] for r in runs]))
        scale = 1.0 / first if first > 0 else float("nan")
        summary[label] = [mean_ci([r[k] * scale for r in runs]) for k in range(episodes)]
        absolute[label] = [mean_ci([r[k] for r in runs]) for k in range(episodes)]
    return {"robot": me, "runs": len(found), "repeats": repeats, "episodes": episodes,
            "curves": curves, "summary": summary, "absolute": absolute}


def report(result: dict, header: str = "") -> tuple[str, str]:
    """(report.md, relative_failures.csv): the mean relative failures at a few episodes."""
    labels = list(result["summary"])
    marks = [k for k in (0, 4, 9, 14, 19, 24, 29, 34) if k < result["episodes"]]
    lines = [header] if header else []
    lines += [f"Failure rates relative to the first episode (mean [95 % CI]) over {result['runs']} "
              f"exploration runs x {result['repeats']} replays; thesis Fig. 9.16: about half the "
              "failures after about 15 episodes at 0 % unknown, random choice flat, 35 % close "
              "to random.", "",
              "| episode | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for k in marks:
        lines.append(f"| {k + 1} | " + " | ".join(result["summary"][lab][k].text(2) for lab in labels) + " |")
    if "absolute" in result:
        lines += ["", "The failure rates themselves (share of the demonstrator's successes the imitator "
                  "fails at, mean [95 % CI]):", "",
                  "| episode | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
        for k in marks:
            lines.append(f"| {k + 1} | " + " | ".join(result["absolute"][lab][k].text(2) for lab in labels)
                         + " |")
    csv = ["episode," + ",".join(f"{lab} mean,{lab} lo,{lab} hi" for lab in labels)]
    for k in range(result["episodes"]):
        csv.append(f"{k + 1}," + ",".join(
            f"{e.mean:.4g},{e.lo:.4g},{e.hi:.4g}" for e in (result["summary"][lab][k] for lab in labels)))
    return "\n".join(lines) + "\n", "\n".join(csv) + "\n"


def plot(result: dict, path: Path) -> None:
    """Fig. 9.16's curves: mean relative failures per episode, one line per condition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    x = np.arange(1, result["episodes"] + 1)
    for lab, est in result["summary"].items():
        m = np.array([e.mean for e in est])
        ax.plot(x, m, label=lab, ls="--" if lab == "random" else "-")
        if lab.startswith("0%"):
            ax.fill_between(x, [e.lo for e in est], [e.hi for e in est], alpha=0.2)
    ax.set_xlabel("episode")
    ax.set_ylabel("failures / failures in episode 1")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
