"""A picture like Fig. 7.5: the motor commands a learned skill chooses over an angle x distance grid.

§7.4 shows, for the skill "decrease the angle to the object", the rotational and the forward
speed the error minimizer (§6.2.3) picks at each point of a 30 x 30 grid of (angle, distance)
to the object: blue for full positive, red for full negative, white for zero. We rebuild the
robot's skill layer from its checkpoint (`knowledge/<robot>.json`) and ask it the same question:
for each grid point a perception with only that object, the skill's run calibrated from the
robot's own extremes, and one minimizer call with its best models.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swarm.rundir import read_jsonl  # noqa: E402
from swarm.skill.layer import SkillLayer  # noqa: E402

SKILL = "decrease angle(object)"


def commands(layer: SkillLayer, action: str = SKILL, n: int = 30) -> tuple[np.ndarray, ...]:
    """(angles, distances, forward (n, n), turn (n, n)) chosen by `action` over the grid."""
    index = next(i for i, a in enumerate(layer.actions) if a.name == action)
    bound = layer.actions[index]
    obj = bound.objects[0]
    lo, hi = layer.extremes.range("distance", obj)
    angles = np.linspace(-np.pi, np.pi, n)
    distances = np.linspace(lo, hi, n)
    forward, turn = np.zeros((n, n)), np.zeros((n, n))
    for i, d in enumerate(distances):
        for j, a in enumerate(angles):
            percept = {(obj, "angle"): float(a), (obj, "distance"): float(d)}
            m = layer.plan(bound, percept)
            forward[i, j], turn[i, j] = (np.nan, np.nan) if m is None else (m[0], m[1])
    return angles, distances, forward, turn


def skill_map(knowledge: Path, path: Path, action: str = SKILL) -> Path | None:
    """Draw Fig. 7.5 for the robot whose checkpoint is `knowledge`; None if it has no such skill."""
    data = json.loads(Path(knowledge).read_text())
    layer_data = (data.get("controller") or {}).get("skill_layer")
    if not layer_data:
        return None
    layer = SkillLayer.from_dict(layer_data)
    if not any(a.name == action for a in layer.actions):
        return None
    angles, distances, forward, turn = commands(layer, action)
    fig, axes = plt.subplots(2, 1, figsize=(5.5, 6.5), sharex=True)
    extent = (np.degrees(angles[0]), np.degrees(angles[-1]), distances[0], distances[-1])
    for ax, values, title in ((axes[0], turn, "turn rate (+ = left)"),
                              (axes[1], forward, "forward speed")):
        im = ax.imshow(values, origin="lower", aspect="auto", extent=extent, cmap="RdBu",
                       vmin=-1.0, vmax=1.0)
        ax.set_title(f"{action}: {title}", fontsize=9)
        ax.set_ylabel("distance to object (m)")
    axes[1].set_xlabel("angle to object (degrees, + = left)")
    fig.colorbar(im, ax=axes, shrink=0.8, label="command (fraction of the limit)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def model_shares(status_files: list[Path], features: tuple[str, ...] = ("angle", "distance"),
                 bin_seconds: float = 300.0) -> dict[str, list]:
    """§7.4's model switching: per feature and time bin, the share of the status reports in
    which the RBF (not the polynomial) was the best model (Eq. 6.11), as the mean over runs with
    a 95 % interval. Reports before a feature has a fitted model (kind -1) do not count."""
    from swarm.experiment.stats import mean_ci

    per_run: dict[str, list[dict[int, list[float]]]] = {f: [] for f in features}
    for path in status_files:
        bins: dict[str, dict[int, list[float]]] = {f: {} for f in features}
        for row in read_jsonl(path):
            try:
                t, extra = float(row["t"]), row.get("extra") or {}
            except (ValueError, KeyError, TypeError):
                continue
            for f in features:
                kind = extra.get(f"model_{f}_rbf")
                if kind in (0.0, 1.0):
                    bins[f].setdefault(int(t // bin_seconds), []).append(float(kind))
        for f in features:
            if bins[f]:
                per_run[f].append(bins[f])
    out: dict[str, list] = {}
    for f, runs in per_run.items():
        if not runs:
            continue
        n_bins = 1 + max(max(b) for b in runs)
        out[f] = [mean_ci([float(np.mean(b[i])) for b in runs if i in b]) for i in range(n_bins)]
    return out


def model_plot(shares: dict[str, list], path: Path, bin_seconds: float = 300.0) -> Path:
    """The shares of `model_shares` over simulated time, one line per feature."""
    fig, ax = plt.subplots(figsize=(6.4, 3.4), dpi=90)
    for f, series in shares.items():
        x = [(i + 0.5) * bin_seconds for i, e in enumerate(series) if e.n > 0]
        m = [e.mean for e in series if e.n > 0]
        lo = [e.lo if e.n > 1 else e.mean for e in series if e.n > 0]
        hi = [e.hi if e.n > 1 else e.mean for e in series if e.n > 0]
        line = ax.plot(x, m, marker="o", ms=3, label=f)[0]
        ax.fill_between(x, lo, hi, alpha=0.2, color=line.get_color())
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("share of time RBF is best")
    ax.set_title("Best prediction model: RBF vs polynomial (cf. §7.4)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
