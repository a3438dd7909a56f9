"""PNG plots of an experiment: conditions overlaid, 95 % confidence bands (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from swarm.experiment.stats import Estimate  # noqa: E402

LABELS = {
    "time": ("time per episode (s)", "Time per episode (cf. Figs. 7.3, 8.12, 8.22)"),
    "reward_rate": ("reward per second", "Reward per second (cf. Figs. 7.4, 8.13, 8.23)"),
    "homogeneity": ("G(X)", "Goal-choice homogeneity G(X), Eq. 8.32 (cf. Fig. 8.18)"),
    "failures": ("grasps lost per episode", "Failures (cf. Figs. 9.16, 9.17)"),
    "experience": ("experience size", "Size of the experience (cf. Figs. 7.2, 8.16)"),
    "regions": ("regions", "Number of regions (cf. Figs. 7.2, 8.17)"),
    "imitated": ("imported interactions", "Interactions imported by imitation so far (§8.5)"),
    "base_share": ("share of objects", "Objects per base (cf. Figs. 8.14, 8.15, 8.20, 8.21)"),
    "skill_map": ("command", "Commands of the learned skill 'decrease angle(object)' (cf. Fig. 7.5)"),
    "models": ("share of time", "Best prediction model, RBF vs polynomial (cf. §7.4)"),
}
_STYLE = {"dpi": 90, "figsize": (6.4, 3.8)}


def _band(ax, series: list[Estimate], label: str, color=None) -> None:
    idx = [i + 1 for i, e in enumerate(series) if e.n > 0]
    mean = [e.mean for e in series if e.n > 0]
    line = ax.plot(idx, mean, marker="o", ms=3, label=label, color=color)[0]
    lo = [e.lo if e.n > 1 else e.mean for e in series if e.n > 0]
    hi = [e.hi if e.n > 1 else e.mean for e in series if e.n > 0]
    ax.fill_between(idx, lo, hi, alpha=0.2, color=line.get_color())


def curve(path: Path, metric: str, by_condition: dict[str, list[Estimate]]) -> Path:
    """Mean over seeds per episode index, one line and band per condition."""
    ylabel, title = LABELS[metric]
    fig, ax = plt.subplots(**_STYLE)
    for cond, series in by_condition.items():
        _band(ax, series, cond)
    ax.set_xlabel("episode")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if metric == "homogeneity":
        ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def base_shares(path: Path, by_condition: dict[str, dict[str, list[Estimate]]],
                colours: dict[str, tuple[float, float, float]]) -> Path:
    """Share of objects per base over episodes, one panel per condition (Figs. 8.14, 8.15)."""
    n = len(by_condition)
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, 3.6), dpi=90, sharey=True, squeeze=False)
    for ax, (cond, per_base) in zip(axes[0], by_condition.items()):
        for base, series in per_base.items():
            c = colours.get(base)
            # a near-white or near-black base colour stays readable on the white axes
            _band(ax, series, base, color=c if c and sum(c) < 2.7 else None)
        ax.set_title(cond, fontsize=10)
        ax.set_xlabel("episode")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("share of objects")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle(LABELS["base_share"][1], fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
