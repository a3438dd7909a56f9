"""Motivation layer (thesis Chap. 4, Eq. 4.1-4.5; reward split Eq. 5.11; drives of §7.1 and §8.6).

Pure: perceptions, time and state in; mu, mu^p, the active drive, (r, rho) and the LED well-being
out. No bus, no simulator, no clock, no files.

    layer = build(MotivationConfig(drive="collect_deliver"), {"red": 20.0, "black": 10000.0})
    state = layer.perceive(perception, robot_id)   # MotivationState
    command_led = state.wellbeing

Importing the package is cheap: the names below are resolved on first use (PEP 562), so loading a
scenario (swarm.config, which needs only `swarm.motivation.config`) does not import the layer.
The well-being function is `swarm.motivation.wellbeing.wellbeing` (the module's own name).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from swarm.motivation.config import (
        DRIVES,
        THRESHOLD_REWARD,
        MotivationConfig,
        build,
        build_drive,
        from_table,
    )
    from swarm.motivation.drives import CollectDeliverDrive, Drive, PushDrive
    from swarm.motivation.layer import MotivationLayer
    from swarm.motivation.preprocess import PushFeatures, collected, delivered, push_features
    from swarm.motivation.priority import active_drive, prioritisation
    from swarm.motivation.reward import split_reward
    from swarm.motivation.state import MotivationState

_WHERE = {
    "DRIVES": "config", "MotivationConfig": "config", "build": "config", "build_drive": "config",
    "from_table": "config", "THRESHOLD_REWARD": "config",
    "CollectDeliverDrive": "drives", "Drive": "drives", "PushDrive": "drives",
    "MotivationLayer": "layer",
    "PushFeatures": "preprocess", "collected": "preprocess", "delivered": "preprocess",
    "push_features": "preprocess",
    "active_drive": "priority", "prioritisation": "priority",
    "split_reward": "reward",
    "MotivationState": "state",
}

__all__ = [
    "DRIVES", "THRESHOLD_REWARD", "CollectDeliverDrive", "Drive", "MotivationConfig",
    "MotivationLayer", "MotivationState", "PushDrive", "PushFeatures", "active_drive", "build",
    "build_drive", "collected", "from_table", "delivered", "prioritisation", "push_features", "split_reward",
]


def __getattr__(name: str) -> object:
    if name in _WHERE:
        return getattr(importlib.import_module(f"swarm.motivation.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'swarm.motivation' has no attribute {name!r}")
