"""Knowledge that is not lost (DESIGN.md): a robot's checkpoint in its run directory.

One JSON file per robot, `knowledge/<id>.json`, written atomically (write a temporary file,
flush and fsync it, then rename it over the old one), versioned, never pickle. It holds the
controller's learned knowledge (for `learning`: every strategy's experience, regions, values)
and the motivation layer's state. A robot restarted with the same id and run directory reads
it back and continues from it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from swarm.errors import SwarmError

FORMAT = "swarm.robot.knowledge"
VERSION = 1


class CheckpointError(SwarmError):
    """The checkpoint file is unreadable or of another format/version."""


def path_for(run_dir: Path, robot_id: str) -> Path:
    return Path(run_dir) / "knowledge" / f"{robot_id}.json"


def save(path: Path, robot_id: str, tick: int, t: float, controller: dict[str, Any] | None,
         motivation: dict[str, Any]) -> None:
    """Write the checkpoint atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "version": VERSION, "robot": robot_id, "tick": tick, "t": t,
            "controller": controller, "motivation": motivation}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, allow_nan=False, separators=(",", ":"))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load(path: Path, robot_id: str) -> dict[str, Any] | None:
    """The checkpoint of `robot_id`, or None when there is none yet."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        return None
    except (OSError, json.JSONDecodeError) as e:
        raise CheckpointError(f"cannot read checkpoint {path}: {e}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a robot knowledge checkpoint")
    if data.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {data.get('version')!r}; this build "
                              f"reads version {VERSION}")
    if data.get("robot") != robot_id:
        raise CheckpointError(f"{path} belongs to robot {data.get('robot')!r}, not {robot_id!r}")
    return data
