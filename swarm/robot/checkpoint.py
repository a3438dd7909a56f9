"""Knowledge that is not lost (DESIGN.md): a robot's checkpoint in its run directory.

One JSON file per robot, `knowledge/<id>.json`, written atomically (write a temporary file,
flush and fsync it, then rename it over the old one), versioned, never pickle. It holds the
controller's learned knowledge (for `learning`: every strategy's experience, regions, values)
and the motivation layer's state. A robot restarted with the same id and run directory reads
it back and continues from it.

Damage is detected and survived (issue 8): every checkpoint carries the SHA-256 of its content
(`checksum`, over the canonical JSON of everything else), and the one it replaces is kept as
`<id>.json.prev`. `load` checks the checksum; a corrupt or truncated checkpoint is skipped for
the previous one, and the caller is told (`Loaded.fallback`) so that it can say so. A write
that fails (disk full, a path that cannot be written) raises `CheckpointWriteError` and leaves
the old checkpoint and its predecessor as they were. Version-1 checkpoints (before checksums)
are still read.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from swarm.errors import SwarmError

if TYPE_CHECKING:
    from swarm.robot.core import Robot

log = logging.getLogger(__name__)

FORMAT = "swarm.robot.knowledge"
VERSION = 2
READS = (1, 2)
"""Versions this build reads (1: no checksum)."""


class CheckpointError(SwarmError):
    """The checkpoint file is unreadable or of another format/version."""


class CheckpointWriteError(SwarmError):
    """Writing a checkpoint failed; the previous one is untouched."""


@dataclass(frozen=True)
class Loaded:
    """A checkpoint read back: its data, and why the newest file was skipped (None if it was not)."""

    data: dict[str, Any]
    path: Path
    fallback: str | None = None


def path_for(run_dir: Path, robot_id: str) -> Path:
    return Path(run_dir) / "knowledge" / f"{robot_id}.json"


def previous(path: Path) -> Path:
    return path.with_name(path.name + ".prev")


def checksum(data: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON of `data` without its own `checksum` field."""
    body = {k: v for k, v in data.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":"),
                                     allow_nan=False).encode()).hexdigest()


def save(path: Path, robot_id: str, tick: int, t: float, controller: dict[str, Any] | None,
         motivation: dict[str, Any]) -> None:
    """Write the checkpoint atomically, keeping the one it replaces as `<id>.json.prev`."""
    data = {"format": FORMAT, "version": VERSION, "robot": robot_id, "tick": tick, "t": t,
            "controller": controller, "motivation": motivation}
    tmp = path.with_name(path.name + ".tmp")
    try:
        data["checksum"] = checksum(data)  # ValueError for a NaN, TypeError for a non-JSON value
    except (ValueError, TypeError) as e:
        raise CheckpointWriteError(f"cannot write checkpoint {path}: the knowledge is not plain JSON ({e})") \
            from None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "w") as f:
            json.dump(data, f, allow_nan=False, separators=(",", ":"))
            f.flush()
            os.fsync(f.fileno())
        if path.exists():
            os.replace(path, previous(path))
        os.replace(tmp, path)
    except OSError as e:
        if tmp.is_file():
            tmp.unlink(missing_ok=True)
        raise CheckpointWriteError(f"cannot write checkpoint {path}: {e}") from None


def _read(path: Path, robot_id: str) -> dict[str, Any]:
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CheckpointError(f"cannot read checkpoint {path}: {e}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a robot knowledge checkpoint")
    if data.get("version") not in READS:
        raise CheckpointError(f"{path}: checkpoint version {data.get('version')!r}; this build "
                              f"reads versions {', '.join(map(str, READS))}")
    if data.get("robot") != robot_id:
        raise CheckpointError(f"{path} belongs to robot {data.get('robot')!r}, not {robot_id!r}")
    if data["version"] >= 2 and data.get("checksum") != checksum(data):
        raise CheckpointError(f"{path}: checksum mismatch (corrupt checkpoint)")
    return data


def load(path: Path, robot_id: str) -> Loaded | None:
    """The newest good checkpoint of `robot_id` (the previous one if the newest is damaged), or
    None when there is none yet. CheckpointError when neither is good."""
    path = Path(path)
    try:
        return Loaded(_read(path, robot_id), path)
    except FileNotFoundError:
        newest_error = None
    except CheckpointError as e:
        newest_error = str(e)
    try:
        data = _read(previous(path), robot_id)
    except FileNotFoundError:
        if newest_error is None:
            return None
        raise CheckpointError(f"{newest_error}; no previous checkpoint to fall back to") from None
    except CheckpointError as e:
        raise CheckpointError(f"{newest_error or f'{path} is missing'}; the previous one too: {e}") from None
    return Loaded(data, previous(path), newest_error or f"{path} is missing")


def save_knowledge(robot: Robot, path: Path | None) -> None:
    """Write the robot's checkpoint (after its last step) to `path`; a failed write is logged
    and counted in the robot's status, the previous checkpoint is kept."""
    p = robot.last_perception
    if path is None or p is None:
        return
    k = robot.knowledge()
    try:
        save(path, robot.id, p.tick, p.t, k["controller"], k["motivation"])
    except CheckpointWriteError as e:
        robot.checkpoint_failures += 1
        log.error("robot %s: %s; the previous checkpoint is kept (%d failed writes)",
                  robot.id, e, robot.checkpoint_failures)
