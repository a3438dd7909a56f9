"""Headless top-down picture of the arena, rendered by PyBullet's TinyRenderer (CPU, no display).

Used by `Simulation.render_png` for reports and debugging. The camera looks straight down on
the arena centre; its field of view is chosen so the whole arena and its walls fit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from world.arena import WALL_THICKNESS
from world.engine import pybullet as p

CAMERA_FOV = 40.0
"""Vertical field of view of the camera, degrees."""


def top_down_image(client: int, arena_size: tuple[float, float], size: int = 480) -> np.ndarray:
    """An RGB image (size, size, 3) of the arena seen from above; +x right, +y up."""
    half = max(arena_size) / 2 + WALL_THICKNESS + 0.2
    height = half / math.tan(math.radians(CAMERA_FOV) / 2)
    view = p.computeViewMatrix(cameraEyePosition=[0, 0, height], cameraTargetPosition=[0, 0, 0],
                               cameraUpVector=[0, 1, 0], physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(CAMERA_FOV, 1.0, height * 0.5, height * 1.5,
                                        physicsClientId=client)
    w, h, rgba, _, _ = p.getCameraImage(size, size, view, proj, shadow=0,
                                        lightDirection=[0.3, 0.2, 1.0],
                                        renderer=p.ER_TINY_RENDERER, physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]


def render_top_down(client: int, arena_size: tuple[float, float], path: str | Path,
                    size: int = 480) -> None:
    """Write the top-down image as a PNG file."""
    from matplotlib.image import imsave

    imsave(str(path), top_down_image(client, arena_size, size))
