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

Further choices (ours):
- R1's network and each demonstrator's are learned, for their distance, on the objects both
  were seen exploring (R1: revealed so far; the demonstrator: a definite result left after the
  masking), or with `objects = "own"` each on all its rows (swarm/affordance/distance.py, beside
  Eq. 9.29); with clusters per cluster. A demonstrator with nothing to compare has no distance;
  with no distance at all the choice is random.
- A chosen demonstrator with no success on any object whose outcome R1 knows gives nothing to
  imitate and so no failure signal: with `no_success = "zero"` (the default; the thesis counts
  failure signals, §9.7.1.3, and there are none) its episode counts as failure rate 0, with
  "drop" it is left out of its run's mean. How many there were is reported either way.
- Statistics (issue 19): a run's curve is the mean over its `repeats` replays (the replays
  differ in the order R1 learns and in the masking, not in the physics); the means and 95 %
  intervals are over the independent exploration runs, one value per run and episode.
  Relative failures divide by the runs' mean at episode 1 (the thesis: "relatively to the
  number of failure signals received in the first episode").
- Trials (Fig. 9.17's x axis) are these episodes: one test of R1's, one choice, one imitation.
  §9.7.4 needs "over 65 trials" without clustering, so the clustered experiment's default is
  `CLUSTERED_EPISODES` = 70 (R1's table of 18 objects holds at most 72 results).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from swarm.affordance.cluster import cluster_objects, object_features
from swarm.affordance.distance import READINGS, choose_imitatee, d_an, d_clustered
from swarm.affordance.network import AffordanceNetwork, learn_network
from swarm.affordance.table import AFFORDANCES, AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.affordances import tables
from swarm.experiment.stats import mean_ci
from swarm.protocol import SeenObject
from swarm.rundir import RunDir

FRACTIONS = (0.0, 0.1, 0.2, 0.35)
"""The unknown fractions of Fig. 9.16."""
EPISODES = 35
"""Episodes of one replay (§9.7.3: "one experiment run consists of 35 episodes")."""
CLUSTERED_EPISODES = 70
"""Episodes (trials) of the clustered experiment (§9.7.4: "it takes over 65 trials")."""
NO_SUCCESS = ("zero", "drop")
"""How an episode with no success to fail at counts (module docstring)."""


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


def distances(own: np.ndarray, demos: dict[str, np.ndarray], groups: Sequence[Sequence[int]],
              objects: str = "shared", eta: float = 0.5,
              learn: Callable[[np.ndarray], AffordanceNetwork] | None = None,
              names: Sequence[str] = AFFORDANCES) -> dict[str, float]:
    """D_AN (one group) or D^c (Eq. 9.32, one group per cluster) of the imitator's rows `own` to
    each demonstrator's (rows of the same objects, nan where unknown), the networks of a pair
    learned on the objects both have a definite result of ("shared") or each on its own
    ("own"); a demonstrator with nothing to compare has none. `learn(rows)` gives a network
    (default: structural EM over `names`)."""
    if objects not in READINGS:
        raise SwarmError(f"objects must be one of {', '.join(READINGS)}, got {objects!r}")
    learn = learn or (lambda rows: learn_network(names, rows)[0])
    mine_seen = ~np.isnan(own).all(axis=1)
    out = {}
    for r, rows in demos.items():
        seen = ~np.isnan(rows).all(axis=1)
        both = mine_seen & seen
        a_idx = [[i for i in g if (both if objects == "shared" else mine_seen)[i]] for g in groups]
        b_idx = a_idx if objects == "shared" else [[i for i in g if seen[i]] for g in groups]
        if sum(map(len, a_idx)) == 0 or sum(map(len, b_idx)) == 0:
            continue
        mine = [learn(own[ix]) for ix in a_idx]
        theirs = [learn(rows[ix]) for ix in b_idx]
        if len(groups) == 1:
            out[r] = d_an(mine[0], theirs[0], eta)
        else:
            out[r] = d_clustered(mine, theirs, list(map(len, a_idx)), list(map(len, b_idx)), eta)
    return out


def replay(table: AffordanceTable, me: str, episodes: int = EPISODES, unknown: float = 0.0,
           rng: np.random.Generator | None = None, eta: float = 0.5, random_choice: bool = False,
           clusters: Sequence[Sequence[int]] | None = None, objects: str = "shared") -> list[float]:
    """Failure rate per episode of one replay (module docstring), nan where the chosen
    demonstrator has no success to fail at; with `clusters` (object ids per cluster) one network
    per cluster and the cluster-weighted distance (Eq. 9.32). `objects`: which rows a pair's
    networks are learned on (swarm/affordance/distance.py, beside Eq. 9.29)."""
    if objects not in READINGS:  # before the first episode
        raise SwarmError(f"objects must be one of {', '.join(READINGS)}, got {objects!r}")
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
    memo: dict[bytes, AffordanceNetwork] = {}

    def net(rows: np.ndarray) -> AffordanceNetwork:
        key = rows.tobytes()  # (n, p) with p fixed: the length tells n
        if key not in memo:
            memo[key] = learn_network(table.affordances, rows)[0]
        return memo[key]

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
            dist = distances(own, demos, groups, objects, eta, net)
            choice = choose_imitatee(me, dist) or sorted(demos)[int(rng.integers(len(demos)))]
        out.append(failure_rate(demos[choice], truth))
    return out


def object_clusters(run_dir: Path, me: str) -> list[list[int]] | None:
    """§9.7.4's clusters of the objects `me` saw (their properties in its knowledge), or None."""
    import json

    f = RunDir(run_dir).knowledge(me)
    objs = ((json.loads(f.read_text()).get("controller") or {}).get("objects")) if f.exists() else None
    if not objs:
        return None
    seen = [SeenObject(o["id"], o["shape"], o["width"], o["height"], o["mass"], o["friction"], 0, 0, 0, 0)
            for o in objs]
    labels = cluster_objects(object_features(seen))
    return [[o.id for o, lab in zip(seen, labels) if lab == c] for c in sorted(set(labels.tolist()))]


def per_run(replays: Sequence[Sequence[float]], no_success: str = "zero") -> tuple[np.ndarray, int]:
    """One run's curve, the mean over its replays at each episode, and how many (replay,
    episode) pairs had no success to fail at; those count as 0 ("zero") or are left out
    ("drop"; an episode none of whose replays had one is then nan)."""
    x = np.asarray(replays, dtype=float).reshape(len(replays), -1)
    empty = np.isnan(x)
    if no_success == "zero":
        return np.where(empty, 0.0, x).mean(axis=0), int(empty.sum())
    if no_success == "drop":
        kept = (~empty).sum(axis=0)
        return np.where(kept > 0, np.nansum(x, axis=0) / np.maximum(kept, 1), np.nan), int(empty.sum())
    raise SwarmError(f"no_success must be 'zero' or 'drop', got {no_success!r}")


def experiment(run_dirs: Sequence[Path], me: str, episodes: int = EPISODES,
               fractions: Sequence[float] = FRACTIONS, repeats: int = 10, seed: int = 0,
               clustered: bool = False, objects: str = "shared", no_success: str = "zero") -> dict:
    """Failure rates per episode for each unknown fraction and for random choice (and with
    `clustered` the clustered choice, §9.7.4, Fig. 9.17, at the first fraction): `repeats`
    replays of each run's table make one curve per run (`per_run`); means and 95 % intervals
    are over the runs, absolute and relative to the runs' mean at episode 1."""
    found = [(rd, tables(rd).get(me)) for rd in run_dirs]
    found = [(rd, t) for rd, t in found if t is not None]
    if not found:
        raise SwarmError(f"no run has an affordance table of {me!r}")
    ss = np.random.SeedSequence(seed)
    curves: dict[str, list[list[float]]] = {}
    runs_of: dict[str, list[np.ndarray]] = {}
    empty: dict[str, tuple[int, int]] = {}
    conditions = [*((f"{f:.0%} unknown", f, False, False) for f in fractions), ("random", 0.0, True, False)]
    if clustered:
        conditions.append((f"clustered, {fractions[0]:.0%} unknown", fractions[0], False, True))
    for label, frac, rand, clus in conditions:
        replays, run_curves, n_empty = [], [], 0
        for rd, t in found:
            groups = object_clusters(rd, me) if clus else None
            mine = [replay(t, me, episodes, frac, np.random.default_rng(child), random_choice=rand,
                           clusters=groups, objects=objects) for child in ss.spawn(repeats)]
            curve, k = per_run(mine, no_success)
            replays += mine
            run_curves.append(curve)
            n_empty += k
        curves[label], runs_of[label] = replays, run_curves
        empty[label] = (n_empty, len(replays) * episodes)
    summary, absolute = {}, {}
    for label, rc in runs_of.items():
        first = float(np.nanmean([c[0] for c in rc]))
        scale = 1.0 / first if first > 0 else float("nan")
        summary[label] = [mean_ci([c[k] * scale for c in rc]) for k in range(episodes)]
        absolute[label] = [mean_ci([c[k] for c in rc]) for k in range(episodes)]
    return {"robot": me, "runs": len(found), "repeats": repeats, "episodes": episodes,
            "objects": objects, "no_success": no_success, "curves": curves, "per_run": runs_of,
            "empty": empty, "summary": summary, "absolute": absolute}


def report(result: dict, header: str = "") -> tuple[str, str]:
    """(report.md, relative_failures.csv): the mean relative failures at a few episodes."""
    labels = list(result["summary"])
    marks = [k for k in (0, 4, 9, 14, 19, 24, 29, 34, 44, 54, 64, 69) if k < result["episodes"]]
    lines = [header] if header else []
    lines += [f"Failure rates relative to the first episode (mean [95 % CI]) over {result['runs']} "
              f"independent exploration runs (each run's value: the mean of its {result['repeats']} "
              "replays); thesis Fig. 9.16: about half the failures after about 15 episodes at 0 % "
              "unknown, random choice flat, 35 % close to random; Fig. 9.17: clustered at half "
              "after 35 trials, not clustered flat for over 55.", "",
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
    if "empty" in result:
        how = ("counted as failure rate 0 (no imitated step, no failure signal)"
               if result.get("no_success", "zero") == "zero" else "left out of their run's mean")
        lines += ["", f"Episodes whose chosen demonstrator had no success to fail at, {how}:", "",
                  "| condition | such episodes | of |", "|---|---|---|"]
        for lab in labels:
            k, n = result["empty"][lab]
            lines.append(f"| {lab} | {k} | {n} |")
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
