"""State abstraction xi: I_s -> S by nearest neighbour over stored observations (§5.4, Eq. 5.21).

Every stored observation carries the label of one region; xi(o) is the label of the stored
observation nearest to o (1-NN). Regions are therefore unions of Voronoi cells, and split and
merge (§5.5) are relabellings that never move a point.

Operations the thesis asks to be efficient (§5.4): insertion, deletion, query. The thesis points
to incremental kd-trees (BKD-tree); we get the same amortised behaviour from a static
`scipy.spatial.cKDTree` plus
- a brute-force buffer of the points inserted since the last build (searched with numpy), and
- tombstones for deleted points (a query asks the tree for more neighbours until a live one
  turns up);
the tree is rebuilt over the live points once the buffer holds more than
max(`buffer_size`, n/16) points or a `dead_fraction` of the tree is dead, so a rebuild
(O(n log n)) is paid once per Omega(n) updates.

Scaling: distances and angles have different units, so dimension i is divided by `scale[i]`
before any distance is taken (e.g. scale 1 m for distances, pi rad for angles makes "one metre"
as different as "half a turn"). Angles are not wrapped: give them in (-pi, pi] or as cos/sin.
Ties between equally near points go to the tree's point, then to the lower slot: a pseudo-metric
(§5.4) makes equal observations the same observation, and which label wins among them is
arbitrary but deterministic.

Region ids are integers handed out in increasing order and never reused; a region exists while
at least one stored observation carries its label.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from scipy.spatial import cKDTree

from swarm.strategy.config import StrategyError


class Abstraction:
    """1-NN state abstraction xi (Eq. 5.21) with insertion, deletion, split and merge (§5.4-5.5)."""

    def __init__(self, dim: int, scale: Sequence[float] | None = None, buffer_size: int = 64,
                 dead_fraction: float = 0.25) -> None:
        self.dim = int(dim)
        self.scale = np.ones(self.dim) if scale is None else np.asarray(scale, dtype=float)
        if self.scale.shape != (self.dim,) or np.any(self.scale <= 0):
            raise StrategyError(f"observation scale must be {self.dim} positive numbers")
        self.buffer_size = int(buffer_size)
        self.dead_fraction = float(dead_fraction)
        cap = 64
        self._pts = np.zeros((cap, self.dim))
        self._lab = np.full(cap, -1, dtype=np.int64)
        self._alive = np.zeros(cap, dtype=bool)
        self._ids = np.full(cap, -1, dtype=np.int64)
        self._used = 0  # slots [0, _used) hold points
        self._ntree = 0  # slots [0, _ntree) are in the tree, [_ntree, _used) in the buffer
        self._tree: cKDTree | None = None
        self._tree_dead = 0
        self._slot: dict[int, int] = {}
        self._ordered = True  # _ids[:_used] strictly increasing (ids arrive in order)
        self._size: dict[int, int] = {}  # region -> number of stored observations
        self._next_region = 0
        self.rebuilds = 0

    # -- regions ------------------------------------------------------------------------------
    @property
    def regions(self) -> list[int]:
        """Existing regions, ascending."""
        return sorted(self._size)

    @property
    def n_regions(self) -> int:
        return len(self._size)

    @property
    def next_region(self) -> int:
        """The id the next new region will get."""
        return self._next_region

    def has_region(self, region: int) -> bool:
        return region in self._size

    def size(self, region: int) -> int:
        """Number of stored observations labelled `region`."""
        return self._size.get(region, 0)

    def new_region(self) -> int:
        """Reserve a fresh region id (it exists once an observation carries it)."""
        self._next_region += 1
        return self._next_region - 1

    # -- points -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._slot)

    def __contains__(self, id_: int) -> bool:
        return id_ in self._slot

    def insert(self, id_: int, observation: np.ndarray, region: int | None = None) -> int:
        """Store an observation under `id_` with `region`, by default xi(o) (a first region if
        nothing is stored yet). Returns its region."""
        if id_ in self._slot:
            raise StrategyError(f"observation {id_} is already stored")
        p = np.asarray(observation, dtype=float).reshape(self.dim) / self.scale
        if region is None:
            region = self._query_scaled(p[None])[1][0] if self._slot else self.new_region()
        region = int(region)
        if region >= self._next_region:
            self._next_region = region + 1
        if self._used == len(self._lab):
            self._make_room()
        k = self._used
        if k and id_ <= self._ids[k - 1]:
            self._ordered = False
        self._pts[k], self._lab[k], self._alive[k], self._ids[k] = p, region, True, id_
        self._used += 1
        self._slot[id_] = k
        self._size[region] = self._size.get(region, 0) + 1
        if self._used - self._ntree > max(self.buffer_size, len(self._slot) // 16):
            self.rebuild()
        return region

    def delete(self, id_: int) -> int:
        """Forget the observation `id_` (horizon, §5.5.5); returns the region it had."""
        k = self._slot.pop(id_)
        region = int(self._lab[k])
        self._alive[k] = False
        if k < self._ntree:
            self._tree_dead += 1
        self._size[region] -= 1
        if self._size[region] == 0:
            del self._size[region]
        if self._ntree and self._tree_dead > self.dead_fraction * self._ntree:
            self.rebuild()
        return region

    def region_of(self, id_: int) -> int:
        """Label of the stored observation `id_`."""
        return int(self._lab[self._slot[id_]])

    def regions_of(self, ids: Iterable[int]) -> np.ndarray:
        """Labels of stored observations (KeyError for an id not stored)."""
        return self._lab[self._slots(ids)]

    def _slots(self, ids: Iterable[int]) -> np.ndarray:
        """Slots of stored ids: a binary search while ids arrived in order (the hot path of
        every heuristic), else one dictionary lookup each; KeyError for an id not stored."""
        if not isinstance(ids, np.ndarray):
            ids = list(ids)
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        if self._ordered and self._used and len(ids):
            k = np.minimum(np.searchsorted(self._ids[:self._used], ids), self._used - 1)
            if np.array_equal(self._ids[k], ids) and self._alive[k].all():
                return k
        slot = self._slot
        return np.fromiter((slot[int(i)] for i in ids), dtype=np.int64, count=len(ids))

    def members(self, region: int) -> np.ndarray:
        """Ids of the stored observations labelled `region`, ascending."""
        used = slice(0, self._used)
        ids = self._ids[used][self._alive[used] & (self._lab[used] == region)]
        return ids if self._ordered else np.sort(ids)  # slots in id order need no sort

    def ids(self) -> np.ndarray:
        """All stored ids, ascending."""
        used = slice(0, self._used)
        return np.sort(self._ids[used][self._alive[used]])

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """(observations in raw units, their region labels) of every stored observation."""
        used = slice(0, self._used)
        alive = self._alive[used]
        return self._pts[used][alive] * self.scale, self._lab[used][alive].copy()

    # -- queries ------------------------------------------------------------------------------
    def query(self, observation: np.ndarray) -> int:
        """xi(o): the region of the stored observation nearest to o (Eq. 5.21)."""
        return int(self.query_many(np.asarray(observation, dtype=float).reshape(1, self.dim))[0])

    def query_many(self, observations: np.ndarray) -> np.ndarray:
        """xi for each row of `observations`."""
        return self._query_scaled(self._scaled(observations))[1]

    def nearest(self, observation: np.ndarray) -> int:
        """Id of the stored observation nearest to o."""
        return int(self.nearest_many(np.asarray(observation, dtype=float).reshape(1, self.dim))[0])

    def nearest_many(self, observations: np.ndarray) -> np.ndarray:
        """Id of the nearest stored observation for each row."""
        return self._ids[self._query_scaled(self._scaled(observations))[0]]

    def _scaled(self, observations: np.ndarray) -> np.ndarray:
        return np.asarray(observations, dtype=float).reshape(-1, self.dim) / self.scale

    def _query_scaled(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(slots, labels) of the nearest live points to the scaled queries q."""
        if not self._slot:
            raise StrategyError("the abstraction holds no observation yet")
        best_d = np.full(len(q), np.inf)
        best = np.full(len(q), -1, dtype=np.int64)
        if self._ntree and self._ntree > self._tree_dead:
            best_d, best = self._query_tree(q)
        if self._used > self._ntree:
            buf = np.arange(self._ntree, self._used)[self._alive[self._ntree:self._used]]
            if len(buf):
                for lo in range(0, len(q), 256):  # keep the (queries x buffer) block small
                    qq = q[lo:lo + 256]
                    d2 = ((qq[:, None, :] - self._pts[buf][None, :, :]) ** 2).sum(axis=2)
                    j = d2.argmin(axis=1)
                    dj = d2[np.arange(len(qq)), j]
                    better = dj < best_d[lo:lo + 256]
                    best_d[lo:lo + 256][better] = dj[better]
                    best[lo:lo + 256][better] = buf[j[better]]
        return best, self._lab[best]

    def _query_tree(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self._ntree
        best_d = np.full(len(q), np.inf)
        best = np.full(len(q), -1, dtype=np.int64)
        todo = np.arange(len(q))
        k = 1 if self._tree_dead == 0 else min(n, 4)
        while len(todo):
            d, i = self._tree.query(q[todo], k=k)
            d, i = d.reshape(len(todo), k), i.reshape(len(todo), k)
            alive = self._alive[i]
            found = alive.any(axis=1)
            first = alive.argmax(axis=1)
            rows = np.flatnonzero(found)
            best[todo[rows]] = i[rows, first[rows]]
            best_d[todo[rows]] = d[rows, first[rows]] ** 2
            todo = todo[~found]
            if k == n:
                break
            k = min(n, 4 * k)
        return best_d, best

    # -- structure ----------------------------------------------------------------------------
    def split(self, region: int, groups: Sequence[np.ndarray]) -> list[int]:
        """split(s, l_1..l_n) of §5.5: each group l_i of member ids becomes a new region s_i; the
        other members of s go to the new region of their nearest grouped observation (Eq. 5.22);
        s is removed. Returns [s_1..s_n]."""
        if region not in self._size:
            raise StrategyError(f"region {region} does not exist")
        groups = [np.unique(np.asarray(g, dtype=np.int64)) for g in groups]
        if not groups or any(len(g) == 0 for g in groups):
            raise StrategyError("a split needs at least one group and no empty group")
        allg = np.concatenate(groups)
        if len(np.unique(allg)) != len(allg):
            raise StrategyError("split groups overlap")
        try:
            gslots = self._slots(allg)
        except KeyError:
            gslots = None
        if gslots is None or np.any(self._lab[gslots] != region):
            raise StrategyError(f"split groups must hold only members of region {region}")
        new = [self.new_region() for _ in groups]
        glabels = np.repeat(np.asarray(new, dtype=np.int64), [len(g) for g in groups])
        used = np.arange(self._used)
        member_slots = used[self._alive[:self._used] & (self._lab[:self._used] == region)]
        rest = np.setdiff1d(member_slots, gslots, assume_unique=True)
        if len(rest):
            _, j = cKDTree(self._pts[gslots]).query(self._pts[rest], k=1)
            self._lab[rest] = glabels[j]
        self._lab[gslots] = glabels
        del self._size[region]
        counts = np.bincount(self._lab[member_slots] - new[0], minlength=len(new))
        for r, c in zip(new, counts):
            self._size[r] = int(c)
        return new

    def merge(self, regions: Sequence[int]) -> int:
        """merge(l_1..l_n) of §5.5: all observations of these regions form one new region."""
        regions = sorted(set(int(r) for r in regions))
        if len(regions) < 2 or any(r not in self._size for r in regions):
            raise StrategyError(f"merge needs at least two existing regions, got {regions}")
        new = self.new_region()
        mask = np.isin(self._lab[:self._used], regions) & self._alive[:self._used]
        self._lab[:self._used][mask] = new
        self._size[new] = sum(self._size.pop(r) for r in regions)
        return new

    # -- maintenance --------------------------------------------------------------------------
    def rebuild(self) -> None:
        """Compact the live points and rebuild the kd-tree over all of them."""
        live = np.flatnonzero(self._alive[:self._used])
        n = len(live)
        for arr in (self._pts, self._lab, self._ids):
            arr[:n] = arr[live]
        self._alive[:n], self._alive[n:] = True, False
        self._used = self._ntree = n
        self._tree_dead = 0
        self._tree = cKDTree(self._pts[:n]) if n else None
        self._slot = dict(zip(self._ids[:n].tolist(), range(n)))
        self._ordered = bool(np.all(np.diff(self._ids[:n]) > 0))
        self.rebuilds += 1

    def _make_room(self) -> None:
        if len(self._slot) < len(self._lab) // 2:
            self.rebuild()
            if self._used < len(self._lab):
                return
        cap = 2 * len(self._lab)
        for name in ("_pts", "_lab", "_alive", "_ids"):
            old = getattr(self, name)
            new = np.zeros((cap,) + old.shape[1:], dtype=old.dtype)
            new[:len(old)] = old
            setattr(self, name, new)

    def load(self, ids: np.ndarray, observations: np.ndarray, labels: np.ndarray,
             next_region: int) -> None:
        """Replace the content by these (id, observation, region) triples (checkpoint restore)."""
        ids = np.asarray(ids, dtype=np.int64)
        n = len(ids)
        cap = max(64, 2 * n)
        self._pts = np.zeros((cap, self.dim))
        self._lab = np.full(cap, -1, dtype=np.int64)
        self._alive = np.zeros(cap, dtype=bool)
        self._ids = np.full(cap, -1, dtype=np.int64)
        self._pts[:n] = self._scaled(observations) if n else 0
        self._lab[:n], self._ids[:n], self._alive[:n] = labels, ids, True
        self._used = self._ntree = n
        self._tree_dead = 0
        self._tree = cKDTree(self._pts[:n]) if n else None
        self._slot = dict(zip(ids.tolist(), range(n)))
        self._ordered = bool(np.all(np.diff(ids) > 0))
        vals, counts = np.unique(np.asarray(labels, dtype=np.int64), return_counts=True)
        self._size = dict(zip(vals.tolist(), counts.tolist()))
        self._next_region = max(int(next_region), int(vals.max()) + 1 if n else 0)
