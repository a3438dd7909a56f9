"""Suite-wide collection order for `make test`'s pytest-xdist workers (`--dist loadgroup`).

Tests go to whichever worker is free, one at a time, so the longest ones are collected first
(the tail of the run is then short tests, not one worker still busy with a long one while the
other idles). A module whose tests share a module-scoped fixture (one fleet run read by several
tests) is kept on one worker, so that run is made once.
"""

from __future__ import annotations

import pytest

# seconds of the slowest tests on a quiet 2-core machine (`make test` prints them); only the
# order matters, and a test missing here simply runs after these
LONGEST = {
    "tests/strategy/test_maze.py::test_thesis_heuristics_learn_a_shortest_path_in_most_runs": 150,
    "tests/strategy/test_carry.py::test_the_rich_option_is_greedy_while_holding_in_nine_of_ten_seeds": 110,
    "tests/integration/test_inproc.py": 80,
    "tests/integration/test_dask.py": 50,
    "tests/strategy/test_carry.py::test_the_thesis_reading_of_the_splits_fails_here": 45,
    "tests/bus/test_codec_fuzz.py": 40,
    "tests/strategy/test_carry.py::test_the_abstraction_tells_holding_from_not_holding": 35,
    "tests/skill/test_layer.py::test_notified_actions_reach_their_goal_in_exploitation_mode": 30,
    "tests/integration/test_core.py": 30,
    "tests/strategy/test_maze.py": 25,
    "tests/integration/test_faults.py": 25,
    "tests/integration/test_fleet.py": 25,
    "tests/integration/test_experiment.py": 20,
    "tests/integration/test_learned_skills.py": 20,
    "tests/integration/test_secure.py": 20,
    "tests/integration/test_demo.py": 20,
    "tests/integration/test_view.py": 20,
}


def _weight(nodeid: str) -> float:
    """The weight of the longest entry of LONGEST that is a prefix of the test's id."""
    keys = [k for k in LONGEST if nodeid == k or nodeid.startswith((k + "::", k + "["))]
    return LONGEST[max(keys, key=len)] if keys else 0.0


def _shares_a_module_fixture(item: pytest.Item) -> bool:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    return any(d.scope != "function" and d.baseid
               for defs in info.name2fixturedefs.values() for d in defs)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if _shares_a_module_fixture(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
    items.sort(key=lambda item: -_weight(item.nodeid))  # stable: ties keep the file order
