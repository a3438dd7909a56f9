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

Encoding (version 3): orjson, once. The checksum is the SHA-256 of the canonical encoding of the
body (orjson, keys sorted), and the file is that very encoding with the checksum appended, so a
save encodes the knowledge once (version 2 encoded it twice with the json module: 350 ms for the
1.2 MB checkpoint of a robot with learned skills, every 10 simulated seconds, a fifth of its run;
now about 15 ms). orjson writes NaN and infinity as null where json refused them, so the finite
check that made such knowledge a failed write is explicit (`_check_plain`). Version-2 files
(checksums over the json module's canonical text) are still read and verified.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import orjson

from swarm.errors import SwarmError
from swarm.rundir import RunDir, atomic_write_bytes, previous

if TYPE_CHECKING:
    from swarm.robot.core import Robot

log = logging.getLogger(__name__)

FORMAT = "swarm.robot.knowledge"
VERSION = 3
READS = (1, 2, 3)
"""Versions this build reads (1: no checksum; 2: checksum over the json module's canonical text)."""
_CANONICAL = orjson.OPT_SORT_KEYS | orjson.OPT_NON_STR_KEYS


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
    return RunDir(run_dir).knowledge(robot_id)


def checksum(data: dict[str, Any]) -> str:
    """SHA-256 of the canonical encoding of `data` without its own `checksum` field (the
    encoding of its version: orjson from version 3, the json module before)."""
    body = {k: v for k, v in data.items() if k != "checksum"}
    if data.get("version", VERSION) >= 3:
        return hashlib.sha256(orjson.dumps(body, option=_CANONICAL)).hexdigest()
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":"),
                                     allow_nan=False).encode()).hexdigest()


def _check_plain(value: Any) -> None:
    """ValueError for a NaN or infinity anywhere in `value` (orjson would write null)."""
    stack = [value]
    while stack:
        x = stack.pop()
        if type(x) is float:
            if not math.isfinite(x):
                raise ValueError(f"{x!r} is not a JSON number")
        elif isinstance(x, dict):
            stack.extend(x.values())
        elif isinstance(x, (list, tuple)):
            try:  # a list of numbers (the bulk: training rows) is summed in C: finite or not
                if math.isfinite(sum(x)):
                    continue
            except (TypeError, OverflowError):  # not all numbers (or an int past float): each
                pass
            stack.extend(x)


def encode(data: dict[str, Any]) -> bytes:
    """The file's bytes: the canonical encoding of `data` with its checksum as the last field.
    ValueError for a NaN or infinity, TypeError for a value JSON has no form for."""
    _check_plain(data)
    try:
        body = orjson.dumps(data, option=_CANONICAL)
    except orjson.JSONEncodeError as e:
        raise TypeError(str(e)) from None
    digest = hashlib.sha256(body).hexdigest()
    return body[:-1] + (b',' if len(body) > 2 else b'') + b'"checksum":"' + digest.encode() + b'"}'


def encode_checkpoint(robot_id: str, tick: int, t: float, controller: dict[str, Any] | None,
                      motivation: dict[str, Any]) -> bytes:
    """A checkpoint's bytes (what `save` writes and the robot's knowledge queryable answers);
    CheckpointWriteError when the knowledge is not plain JSON."""
    data = {"format": FORMAT, "version": VERSION, "robot": robot_id, "tick": tick, "t": t,
            "controller": controller, "motivation": motivation}
    try:
        return encode(data)
    except (ValueError, TypeError) as e:
        raise CheckpointWriteError(f"cannot write checkpoint of {robot_id}: the knowledge is not "
                                   f"plain JSON ({e})") from None


def write(path: Path, raw: bytes) -> None:
    """Write checkpoint bytes atomically, keeping the file they replace as `<id>.json.prev`."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, raw, keep_previous=True)
    except OSError as e:
        raise CheckpointWriteError(f"cannot write checkpoint {path}: {e}") from None


def save(path: Path, robot_id: str, tick: int, t: float, controller: dict[str, Any] | None,
         motivation: dict[str, Any]) -> None:
    """Write the checkpoint atomically, keeping the one it replaces as `<id>.json.prev`."""
    write(path, encode_checkpoint(robot_id, tick, t, controller, motivation))


def parse(raw: bytes, robot_id: str, where: str = "the reply") -> dict[str, Any]:
    """A checkpoint's data from its bytes, checked as `load` checks a file (format, version,
    robot, checksum); CheckpointError otherwise."""
    try:
        data = orjson.loads(raw)
    except orjson.JSONDecodeError as e:
        raise CheckpointError(f"cannot read checkpoint {where}: {e}") from None
    return _check(data, robot_id, where)


def _read(path: Path, robot_id: str) -> dict[str, Any]:
    try:
        data = orjson.loads(Path(path).read_bytes())
    except FileNotFoundError:
        raise
    except (OSError, orjson.JSONDecodeError) as e:
        raise CheckpointError(f"cannot read checkpoint {path}: {e}") from None
    return _check(data, robot_id, path)


def _check(data: Any, robot_id: str, path: Path | str) -> dict[str, Any]:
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


def save_knowledge(robot: Robot, path: Path | None) -> bytes | None:
    """Encode the robot's checkpoint (after its last step) and write it to `path` (if any);
    returns the bytes, None before the first perception or when the knowledge could not be
    encoded. A failed write is logged and counted in the robot's status, the previous checkpoint
    is kept."""
    p = robot.last_perception
    if p is None:
        return None
    k = robot.knowledge()
    try:
        raw = encode_checkpoint(robot.id, p.tick, p.t, k["controller"], k["motivation"])
        if path is not None:
            write(path, raw)
        return raw
    except CheckpointWriteError as e:
        robot.checkpoint_failures += 1
        log.error("robot %s: %s; the previous checkpoint is kept (%d failed writes)",
                  robot.id, e, robot.checkpoint_failures)
        return None


def summary(data: dict[str, Any]) -> dict[str, Any]:
    """What a checkpoint says in a few numbers (`swarm status --knowledge`): time, controller,
    per strategy its regions, experience, episodes, splits and merges, what imitation imported,
    the rows of an affordance table."""
    ctrl = data.get("controller") or {}
    out: dict[str, Any] = {"robot": data.get("robot"), "tick": data.get("tick"), "t": data.get("t"),
                           "controller": sorted(ctrl)}
    strategies = []
    for st in ctrl.get("strategies", []):
        labels = st.get("labels", [])
        exp = st.get("experience", {})
        c = st.get("counters", {})
        strategies.append({"regions": len(set(labels)), "experience": len(labels),
                           "episodes": len(exp.get("episodes", [])) if isinstance(exp, dict) else None,
                           "splits": c.get("splits"), "merges": c.get("merges")})
    if strategies:
        out["strategies"] = strategies
    imitation = ctrl.get("imitation")
    if isinstance(imitation, dict) and isinstance(imitation.get("counters"), dict):
        out["imitation"] = imitation["counters"]
    table = ctrl.get("affordances")
    if isinstance(table, dict) and isinstance(table.get("rows"), dict):
        out["affordance_rows"] = {r: len(rows) for r, rows in table["rows"].items()}
    if isinstance(ctrl.get("demonstrator"), dict):
        out["imitatee"] = ctrl["demonstrator"].get("imitatee")
    return out
