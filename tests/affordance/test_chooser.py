"""Whom to imitate (Eq. 9.31) over an affordance table, and the random reference (pure)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.affordance.chooser import AffordanceChooser, RandomChooser
from swarm.affordance.observer import AffordanceObserver
from swarm.protocol import SeenObject

NAMES = ("seizable", "liftable", "pushable", "pullable")


def _fill(obs: AffordanceObserver, robot: str, pattern, n: int = 12, flip: float = 0.0, seed: int = 0):
    """`robot` was seen testing n objects with results `pattern` (some flipped at random)."""
    rng = np.random.default_rng(seed)
    for o in range(n):
        for a, v in zip(NAMES, pattern(o)):
            obs.table.record(robot, o, a, bool(v) ^ bool(rng.random() < flip))


def test_the_imitatee_is_the_robot_with_the_nearest_affordance_network():
    """me and like seize and lift what is narrow (even ids) and push all; unlike pushes nothing
    and seizes everything."""
    obs = AffordanceObserver("me")
    like_me = lambda o: (o % 2 == 0, o % 2 == 0, 1, o % 2 == 0)  # noqa: E731
    _fill(obs, "me", like_me)
    _fill(obs, "like", like_me, flip=0.05, seed=1)
    _fill(obs, "unlike", lambda o: (1, 0, 0, 1), seed=2)
    chooser = AffordanceChooser(obs)
    assert chooser(["unlike"]) == [], "unlike changed, but like is the imitatee"
    assert chooser.imitatee == "like"
    assert chooser(["like", "unlike"]) == ["like"]
    assert chooser.distances["like"] < chooser.distances["unlike"]
    # beyond the thesis: a threshold below the nearest distance means nobody
    strict = AffordanceChooser(obs, threshold=chooser.distances["like"] / 2)
    assert strict(["like", "unlike"]) == [] and strict.imitatee is None


def test_a_network_is_learned_again_only_when_its_rows_changed():
    obs = AffordanceObserver("me")
    _fill(obs, "me", lambda o: (1, 1, 1, 1))
    _fill(obs, "a", lambda o: (1, 0, 1, 0))
    chooser = AffordanceChooser(obs)
    chooser.update()
    first = {k: v[1] for k, v in chooser._cache.items()}
    key_a, key_me = ("a", tuple(range(12))), ("me", tuple(range(12)))
    assert set(first) == {key_a, key_me}
    chooser.update()
    assert all(chooser._cache[k][1] is first[k] for k in first)
    obs.table.record("a", 99, "pushable", False)  # an object me never explored: not compared
    chooser.update()
    assert chooser._cache[key_a][1] is first[key_a]
    obs.table.record("a", 3, "liftable", True)
    chooser.update()
    assert chooser._cache[key_a][1] is not first[key_a]
    assert chooser._cache[key_me][1] is first[key_me]


def _like_explored_more() -> AffordanceObserver:
    """me and like are built alike and were seen on the same eight small objects; like also on
    twelve big ones that offer it nothing; unlike pushes none of the small ones."""
    obs = AffordanceObserver("me")
    small = lambda o: (o % 2 == 0, o % 2 == 0, 1, o % 2 == 0)  # noqa: E731
    _fill(obs, "me", small, n=8)
    _fill(obs, "like", small, n=8)
    _fill(obs, "unlike", lambda o: (o % 2 == 0, o % 2 == 0, 0, o % 2 == 0), n=8)
    for o in range(8, 20):
        for a in NAMES:
            obs.table.record("like", o, a, False)
    return obs


def test_the_distance_is_taken_on_the_objects_both_were_seen_exploring():
    obs = _like_explored_more()
    shared = AffordanceChooser(obs)
    assert shared(["like", "unlike"]) == ["like"]
    assert shared.distances["like"] == pytest.approx(0.0)
    # the other reading, each network from all of its robot's rows: like's big objects count
    own = AffordanceChooser(obs, objects="own")
    assert own(["like", "unlike"]) == ["unlike"]
    with pytest.raises(ValueError, match="objects must be one of"):
        AffordanceChooser(obs, objects="all")


def test_without_data_of_its_own_nobody_is_chosen_and_clusters_split_the_objects():
    obs = AffordanceObserver("me")
    _fill(obs, "a", lambda o: (1, 1, 1, 1))
    assert AffordanceChooser(obs)(["a"]) == []
    for i in range(6):
        big = i >= 3
        obs.objects[i] = SeenObject(i, "sphere" if big else "cube", 0.22 if big else 0.05, 0.2,
                                    4.5 if big else 1.2, 0.6, 0, 0, 0, 0)
    groups = AffordanceChooser(obs, clustered=True).clusters()
    assert sorted(map(sorted, groups)) == [[0, 1, 2], [3, 4, 5]]
    assert AffordanceChooser(obs).clusters() == [None]


def test_a_robot_sharing_no_cluster_with_the_imitator_is_never_chosen():
    """me explored only small cubes, stranger only big spheres, like the small cubes as me."""
    obs = AffordanceObserver("me")
    for i in range(8):
        big = i >= 4
        obs.objects[i] = SeenObject(i, "sphere" if big else "cube", 0.22 if big else 0.05, 0.2,
                                    4.5 if big else 1.2, 0.6, 0, 0, 0, 0)
    for o in range(4):
        for a in NAMES:
            obs.table.record("me", o, a, True)
            obs.table.record("like", o, a, a != "liftable")
            obs.table.record("stranger", o + 4, a, True)
    ch = AffordanceChooser(obs, clustered=True)
    assert ch(["like", "stranger"]) == ["like"]
    assert "stranger" not in ch.distances or not np.isfinite(ch.distances["stranger"])


def test_the_random_reference_draws_among_the_robots_seen():
    ch = RandomChooser("me", np.random.default_rng(0))
    picks = [ch(["a", "b"]) for _ in range(40)]
    assert {tuple(p) for p in picks} == {("a",), ("b",)}
    assert ch(["me"]) == []
    assert ch.imitatee in {"a", "b"}, "it still draws among those seen before"
