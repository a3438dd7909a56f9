"""Observation windows and the detection of significant well-being changes (§8.2)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.imitation.config import ImitationConfig
from swarm.imitation.window import Window, stretch
from swarm.protocol import Perception, SeenRobot, SelfState

CFG = ImitationConfig(calibration_seconds=1.0, min_steps=3, max_gap=2)


def _feed(w: Window, leds, t0: float = 0.0):
    out = []
    for i, led in enumerate(leds):
        t = t0 + 0.1 * i
        p = Perception(i, t, SelfState(0, 0, "open", False, False))
        out.append(w.add(p, SeenRobot("d", 1.0, 0.0, 0.0, 0.0, float(led))))
    return out


def test_a_jump_after_a_monotonic_drift_returns_the_whole_drift():
    leds = -100 - 0.01 * np.arange(40)
    leds = np.append(leds, leds[-1] + 20)  # a delivery
    got = _feed(Window(CFG), leds)
    assert all(g is None for g in got[:-1])
    assert len(got[-1]) == 41 and got[-1][-1].demonstrator.led == leds[-1]


def test_the_stretch_stops_at_the_previous_significant_change_and_at_a_reversal():
    times = 0.1 * np.arange(12)
    leds = np.array([0, -0.01, -0.02, 10, 9.99, 9.98, 9.97, 9.96, 9.95, 9.94, 9.93, 30])
    assert stretch(leds, times, CFG) == 3  # from the first value after the earlier jump
    rev = np.array([0, -0.01, -0.02, 0.5, 0.49, 0.48, 0.47, 0.46, 0.45, 0.44, 0.43, 30])
    assert stretch(rev, times, CFG) == 3  # the step +0.52 in 0.1 s (5.2/s) is significant
    up = np.array([0, 0.02, 0.04, 0.03, 0.02, 0.01, 0.0, -0.01, -0.02, -0.03, -0.04, 30])
    assert stretch(up, times, CFG) == 2  # the rise before the fall goes against the trend
    assert stretch(leds[:-1], times[:-1], CFG) is None  # no change at the end


def test_nothing_is_imitated_during_calibration_and_an_off_led_is_ignored():
    w = Window(CFG)
    got = _feed(w, [0.0, 0.0, -5.0, -5.01, 15.0])  # LED off for two ticks, jump at 0.4 s
    assert got == [None] * 5
    assert w.first_seen == pytest.approx(0.2) and w.led.span == pytest.approx(20.01)


def test_a_robot_out_of_view_too_long_restarts_its_window():
    w = Window(CFG)
    _feed(w, [-1.0, -1.01, -1.02])
    w.unseen()
    w.unseen()
    assert len(w.frames) == 3
    w.unseen()
    assert len(w.frames) == 0 and w.first_seen == 0.0
