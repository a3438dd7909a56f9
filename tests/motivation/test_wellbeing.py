from __future__ import annotations

import itertools

import numpy as np
import pytest

from swarm.motivation.wellbeing import wellbeing


def test_content_robot_shows_zero():
    assert wellbeing([0.0, 0.0]) == 0.0


def test_wellbeing_is_minus_the_distance_to_the_wellbeing_region():
    assert wellbeing([3.0, 4.0]) == pytest.approx(-5.0)


def test_wellbeing_falls_monotonically_in_each_component_of_mu_p():
    rng = np.random.default_rng(0)
    for base, i, step in itertools.product(rng.uniform(0, 100, (20, 3)), range(3), (1e-3, 1.0, 1e4)):
        more = base.copy()
        more[i] += step
        assert wellbeing(more) < wellbeing(base)


def test_wellbeing_is_linear_in_a_single_drive():
    # Eq. 8.29 rescales linearly: a fall of 10,000 must stay 500 times a fall of 20
    start = 20000.0
    assert (wellbeing([start - 10000.0]) - wellbeing([start])) == \
        pytest.approx(500 * (wellbeing([start - 20.0]) - wellbeing([start])))
