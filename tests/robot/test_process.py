from __future__ import annotations

import pytest

from swarm.robot.process import next_time


@pytest.mark.parametrize("t, period, phase, expected", [
    (0.0, 1.0, 0.0, 1.0),
    (0.0, 1.0, 0.3, 0.3),
    (0.3, 1.0, 0.3, 1.3),
    (0.35, 1.0, 0.3, 1.3),
    (12.0, 10.0, 0.5, 15.0),
    (15.0, 10.0, 0.5, 25.0),
])
def test_next_time_is_on_the_robots_phase_of_the_grid(t, period, phase, expected):
    assert next_time(t, period, phase) == pytest.approx(expected)


def test_a_time_on_the_grid_up_to_rounding_is_not_due_again():
    # 14.0 / 10 - 0.4 == 0.9999999999999999: without care, 14.0 would be "next" after 14.0
    assert next_time(14.0, 10.0, 0.4) == pytest.approx(24.0)
    assert next_time(19.0, 10.0, 0.9) == pytest.approx(29.0)
    for i in range(10):  # every robot of ten, every tick of 0.1 s for 100 s: strictly ahead
        for k in range(1000):
            t = k * 0.1
            for period in (1.0, 10.0):
                assert t + 1e-6 < next_time(t, period, i / 10) <= t + period + 1e-6


def test_a_fleets_statuses_fall_on_different_ticks():
    """Ten robots, status every simulated second, 0.1 s ticks: each robot has its own tick."""
    ticks = {round(next_time(5.0, 1.0, i / 10) * 10) % 10 for i in range(10)}
    assert ticks == set(range(10))
