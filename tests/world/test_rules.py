"""Delivery rule (world.rules): an object is delivered when its centre enters a base."""

from __future__ import annotations

import numpy as np

from world.rules import containing_base, entries, near_wall


def test_containing_base_first_in_config_order_and_strict_radius():
    bases = np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0]])
    radius = np.array([1.0, 1.0, 0.5])
    objs = np.array([[0.6, 0.0], [1.4, 0.0], [5.0, 5.5], [3.0, 3.0]])
    # (0.6, 0) is in bases 0 and 1 → 0; (1.4, 0) only in 1; (5, 5.5) on the edge → outside
    assert containing_base(objs, bases, radius).tolist() == [0, 1, -1, -1]


def test_containing_base_without_bases_or_objects():
    assert containing_base(np.zeros((2, 2)), np.zeros((0, 2)), np.zeros(0)).tolist() == [-1, -1]
    assert containing_base(np.zeros((0, 2)), np.zeros((1, 2)), np.ones(1)).tolist() == []


def test_only_entries_count():
    prev = np.array([-1, 0, 0, -1, 1])
    now = np.array([0, 0, -1, -1, 0])
    # object 0 entered base 0, object 1 stayed, 2 left, 3 outside, 4 moved from base 1 to 0
    assert entries(prev, now).tolist() == [0, 4]


def test_near_wall_measures_the_centre_to_the_closest_wall():
    xy = np.array([[0.0, 0.0], [2.7, 0.0], [0.0, -2.8], [2.5, 2.5], [-2.95, 2.95]])
    assert near_wall(xy, (6.0, 6.0), 0.31).tolist() == [False, True, True, False, True]
    assert near_wall(np.zeros((0, 2)), (6.0, 6.0), 1.0).tolist() == []
