"""Motivation layer (thesis Chap. 4, Eq. 4.1-4.5; reward split Eq. 5.11; drives of §7.1 and §8.6).

Pure: perceptions, time and state in; mu, mu^p, the active drive, (r, rho) and the LED well-being
out. No bus, no simulator, no clock, no files.

    layer = build(MotivationConfig(drive="collect_deliver"), {"red": 20.0, "black": 10000.0})
    state = layer.perceive(perception, robot_id)   # MotivationState
    command_led = state.wellbeing
"""

from __future__ import annotations

from swarm.motivation.config import DRIVES, MotivationConfig, build, build_drive, from_table
from swarm.motivation.drives import CollectDeliverDrive, Drive, PushDrive
from swarm.motivation.layer import MotivationLayer
from swarm.motivation.preprocess import PushFeatures, collected, delivered, push_features
from swarm.motivation.priority import active_drive, prioritisation
from swarm.motivation.reward import THRESHOLD_REWARD, split_reward
from swarm.motivation.state import MotivationState
from swarm.motivation.wellbeing import wellbeing

__all__ = [
    "DRIVES", "THRESHOLD_REWARD", "CollectDeliverDrive", "Drive", "MotivationConfig",
    "MotivationLayer", "MotivationState", "PushDrive", "PushFeatures", "active_drive", "build",
    "build_drive", "collected", "from_table", "delivered", "prioritisation", "push_features", "split_reward",
    "wellbeing",
]
