"""Whom to imitate (§9.3, Fig. 9.3, Eq. 9.31): the robot whose affordance network is nearest to
one's own, the hook `swarm.imitation.imitator.Imitator.choose` asks.

When the imitator is about to imitate, it builds an affordance network for every robot in its
table, itself included, and compares each with its own (D_AN, Eq. 9.29; with clustering the
cluster-weighted D^c of Eq. 9.32). The imitatee is the nearest other robot (Eq. 9.31); beyond the
thesis (§10.3) nobody if even that one is farther than `threshold`. A robot is imitated only when
it is the imitatee: the hook returns it if it is among the robots whose change was just seen.

Which rows each pair's networks are learned from is `objects` (swarm/affordance/distance.py,
beside Eq. 9.29): by default "shared", the imitator's and the other robot's networks both on the
objects both were seen exploring (per cluster, with clustering); "own", each robot's network on
all its rows. Ours: a network is learned again only when the rows it is learned on changed since
it was last learned (structural EM costs 5-55 ms, `swarm bench affordance`); a robot with fewer
than `min_objects` compared objects (with "shared": objects shared with the imitator), or with
none of the imitator's own to compare with, gives no distance; with no distance at all nobody is
imitated.

`RandomChooser` is the reference of §9.7.3 ("random imitation"): one robot drawn at random
among those seen so far, again at every attempt.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm.affordance.cluster import cluster_objects, object_features
from swarm.affordance.distance import READINGS, choose_imitatee, compared_objects, d_an, d_clustered
from swarm.affordance.network import AffordanceNetwork, learn_network
from swarm.affordance.observer import AffordanceObserver


class AffordanceChooser:
    """Eq. 9.31 over the affordance table of `observer` (module docstring)."""

    def __init__(self, observer: AffordanceObserver, eta: float = 0.5, threshold: float = float("inf"),
                 clustered: bool = False, min_objects: int = 1, objects: str = "shared") -> None:
        if objects not in READINGS:
            raise ValueError(f"objects must be one of {', '.join(READINGS)}, got {objects!r}")
        self.observer = observer
        self.eta = eta
        self.threshold = threshold
        self.clustered = clustered
        self.min_objects = min_objects
        self.objects = objects
        """Which rows a compared pair's networks are learned from (distance.compared_objects)."""
        self._cache: dict[tuple[str, tuple[int, ...]], tuple[bytes, AffordanceNetwork]] = {}
        self.distances: dict[str, float] = {}
        """D_AN (or D^c) of every robot to this one, from the last choice."""
        self.imitatee: str | None = None
        self.choices = 0

    def _network(self, robot: str, objects: Sequence[int], used: set) -> tuple[AffordanceNetwork, int]:
        """`robot`'s network on the rows of `objects` (each has a row) and how many there are."""
        table = self.observer.table
        ids, rows = table.rows(robot, objects)
        key = (robot, tuple(ids))
        used.add(key)
        stamp = rows.tobytes()
        hit = self._cache.get(key)
        if hit is None or hit[0] != stamp:
            net, _ = learn_network(table.affordances, rows)
            self._cache[key] = hit = (stamp, net)
        return hit[1], len(ids)

    def clusters(self) -> list[list[int] | None]:
        """The object clusters (§9.7.4) by the properties of the objects seen; [None] (every
        object in the table) when not clustering or with fewer than three objects seen."""
        objs = self.observer.objects
        ids = sorted(objs)
        if not self.clustered or len(ids) < 3:
            return [None]
        labels = cluster_objects(object_features([objs[i] for i in ids]))
        return [[i for i, lab in zip(ids, labels) if lab == c] for c in sorted(set(labels.tolist()))]

    def update(self) -> str | None:
        """Distances of every robot in the table to this one, and the imitatee (Eq. 9.31)."""
        me = self.observer.robot_id
        table = self.observer.table
        self.choices += 1
        groups = self.clusters()
        self.distances = {}
        used: set = set()
        for robot in table.robots() if table.explored(me) else []:
            if robot == me:
                continue
            mine, theirs = [], []
            for g in groups:
                ids_me, ids_robot = compared_objects(table, me, robot, self.objects, g)
                mine.append(self._network(me, ids_me, used))
                theirs.append(self._network(robot, ids_robot, used))
            if sum(n for _, n in theirs) < self.min_objects or sum(n for _, n in mine) == 0:
                continue
            if len(groups) == 1:
                self.distances[robot] = d_an(mine[0][0], theirs[0][0], self.eta)
            else:
                self.distances[robot] = d_clustered([n for n, _ in mine], [n for n, _ in theirs],
                                                    [k for _, k in mine], [k for _, k in theirs], self.eta)
        self.imitatee = choose_imitatee(me, self.distances, self.threshold)
        for key in [k for k in self._cache if k not in used]:  # networks of rows no longer compared
            del self._cache[key]
        return self.imitatee

    def __call__(self, seen: Sequence[str]) -> list[str]:
        """The `Imitator.choose` hook: of the robots whose change was just seen, the imitatee."""
        best = self.update()
        return [best] if best is not None and best in seen else []

    def status(self) -> dict[str, float]:
        return {"affordance_choices": float(self.choices),
                "affordance_distance": float(self.distances.get(self.imitatee, np.nan)
                                             if self.imitatee else np.nan)}


class RandomChooser:
    """§9.7.3's reference: a demonstrator drawn at random among the robots seen so far."""

    def __init__(self, robot_id: str, rng: np.random.Generator) -> None:
        self.robot_id = robot_id
        self.rng = rng
        self.known: set[str] = set()
        self.imitatee: str | None = None

    def __call__(self, seen: Sequence[str]) -> list[str]:
        self.known.update(r for r in seen if r != self.robot_id)
        pool = sorted(self.known)
        self.imitatee = pool[int(self.rng.integers(len(pool)))] if pool else None
        return [self.imitatee] if self.imitatee in seen else []
