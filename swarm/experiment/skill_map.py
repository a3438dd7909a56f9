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
