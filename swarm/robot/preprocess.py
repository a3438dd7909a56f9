"""The robot's preprocessing of raw perception: I_s (§7.2 Eq. 7.3, §8.6) and I_a (§6.1.3, Eq. 7.6).

The functions are defined in `swarm.preprocess` (pure functions of a `Perception`, which the layers'
benchmarks use too without importing the robot process code); this is the robot's name for them.
"""

from __future__ import annotations

from swarm.preprocess import collect_observation, factored_perception, push_observation

__all__ = ["collect_observation", "factored_perception", "push_observation"]
