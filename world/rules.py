"""Rules of the capture-the-flag task: when an object counts as delivered (thesis §7, §8.6).

An object is delivered when its centre enters a base's disc (2-D distance below the radius); a
raised base (a platform, §8.4.3) takes it only if it arrives lifted above the platform's height.
Only the entry counts: an object that stays in a base (world.respawn = false) or starts in one is
not delivered again until it has left. Pure numpy, so it is tested without PyBullet.
"""

from __future__ import annotations

import numpy as np


def containing_base(object_xy: np.ndarray, base_xy: np.ndarray, base_radius: np.ndarray,
                    object_bottom: np.ndarray | None = None,
                    base_height: np.ndarray | None = None) -> np.ndarray:
    """For each object (M, 2), the index of the first base (config order) whose disc holds its
    centre, or -1. With `object_bottom` (M,) and `base_height` (B,), a raised base (height > 0)
    holds only objects whose bottom is at least its height (carried in lifted)."""
    object_xy = np.asarray(object_xy, dtype=float).reshape(-1, 2)
    base_xy = np.asarray(base_xy, dtype=float).reshape(-1, 2)
    out = np.full(len(object_xy), -1, dtype=int)
    if len(base_xy) == 0 or len(object_xy) == 0:
        return out
    d2 = ((object_xy[:, None, :] - base_xy[None, :, :]) ** 2).sum(axis=2)
    inside = d2 < np.asarray(base_radius, dtype=float)[None, :] ** 2
    if object_bottom is not None and base_height is not None:
        h = np.asarray(base_height, dtype=float)[None, :]
        inside &= (h <= 0) | (np.asarray(object_bottom, dtype=float)[:, None] >= h)
    hit = inside.any(axis=1)
    out[hit] = inside[hit].argmax(axis=1)
    return out


def near_wall(object_xy: np.ndarray, arena_size: tuple[float, float], band: float) -> np.ndarray:
    """For each object (M, 2), whether its centre is closer than `band` to a wall of the arena
    (inner size `arena_size`, centred on the origin)."""
    object_xy = np.asarray(object_xy, dtype=float).reshape(-1, 2)
    half = np.asarray(arena_size, dtype=float) / 2
    return (half[None, :] - np.abs(object_xy)).min(axis=1, initial=np.inf) < band


def entries(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Indices of objects that entered a base this tick: inside one now, and not the same one
    before."""
    previous, current = np.asarray(previous), np.asarray(current)
    return np.flatnonzero((current >= 0) & (current != previous))
