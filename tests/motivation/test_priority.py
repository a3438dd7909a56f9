from __future__ import annotations

import pytest

from swarm.motivation.priority import active_drive, prioritisation


def test_eq_4_5_is_the_excess_over_the_threshold():
    assert prioritisation([5.0, 2.0, 0.5], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]).tolist() == \
        [4.0, 2.0, 0.0]


def test_a_satisfied_drive_gives_0_whatever_its_priority():
    assert prioritisation([0.99, 1.0], [1.0, 1.0], [100.0, 100.0]).tolist() == [0.0, 0.0]


def test_priority_scales_mu_p():
    assert prioritisation([3.0, 3.0], [1.0, 1.0], [1.0, 10.0]).tolist() == [2.0, 20.0]


def test_active_drive_is_the_least_satisfied_after_scaling():
    mu_p = prioritisation([10.0, 2.0], [0.0, 0.0], [1.0, 10.0])
    assert active_drive(mu_p) == 1
    assert active_drive(prioritisation([10.0, 2.0], [0.0, 0.0], [1.0, 1.0])) == 0


def test_ties_go_to_the_first_declared_drive():
    assert active_drive([0.0, 3.0, 3.0]) == 1
    assert active_drive([0.0, 0.0, 0.0]) == 0


def test_no_drives_is_an_error():
    with pytest.raises(ValueError):
        active_drive([])
