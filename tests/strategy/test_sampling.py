"""Sample frequency triggers theta_o, theta_r, theta_t (§5.6)."""

from __future__ import annotations

import numpy as np

from swarm.strategy.config import StrategyConfig
from swarm.strategy.sampling import SampleTrigger


def test_each_condition_triggers_and_resets_the_reference():
    trig = SampleTrigger(theta_o=0.5, theta_r=0.1, theta_t=2.0)
    o = np.zeros(2)
    assert trig.check(o, 1.0, 0.0) == "first"
    assert trig.check(o + 0.3, 1.05, 1.0) is None  # nothing moved enough
    assert trig.check(o + [0.4, 0.4], 1.05, 1.5) == "observation"  # 0.566 > 0.5 from (0, 0)
    assert trig.check(o + [0.4, 0.4], 1.2, 1.6) == "motivation"  # |1.2 - 1.05| > 0.1
    assert trig.check(o + [0.4, 0.4], 1.2, 3.5) is None  # 1.9 s since the last trigger
    assert trig.check(o + [0.4, 0.4], 1.2, 3.7) == "time"
    trig.reset()
    assert trig.check(o, 1.2, 3.8) == "first"


def test_motivation_vector_and_scaled_observation():
    trig = SampleTrigger(theta_o=0.5, theta_r=0.1, theta_t=100.0, scale=(1.0, np.pi))
    trig.check(np.zeros(2), [0.0, 0.0], 0.0)
    assert trig.check(np.array([0.0, 1.0]), [0.0, 0.05], 1.0) is None  # 1 rad / pi < 0.5
    assert trig.check(np.array([0.0, 1.0]), [0.0, 0.2], 2.0) == "motivation"


def test_from_config_uses_its_thresholds():
    cfg = StrategyConfig(theta_o=1.0, theta_r=2.0, theta_t=3.0, observation_scale=(2.0,))
    trig = SampleTrigger.from_config(cfg)
    assert (trig.theta_o, trig.theta_r, trig.theta_t, tuple(trig.scale)) == (1.0, 2.0, 3.0, (2.0,))
    trig.check(np.zeros(1), 0.0, 0.0)
    assert trig.check(np.array([1.9]), 0.0, 0.0) is None  # 1.9 / 2 < 1
