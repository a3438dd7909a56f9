"""Property: after any sequence of insertions, deletions, splits and merges every stored
observation maps to exactly one existing region (§5.4-5.5)."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.strategy.abstraction import Abstraction

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

ops = st.lists(
    st.one_of(
        st.tuples(st.just("insert"), st.floats(-5, 5), st.floats(-5, 5)),
        st.tuples(st.just("delete"), st.integers(0, 10**6)),
        st.tuples(st.just("split"), st.integers(0, 10**6), st.integers(1, 4)),
        st.tuples(st.just("merge"), st.integers(0, 10**6), st.integers(0, 10**6)),
    ),
    min_size=1, max_size=80,
)


@hypothesis.settings(max_examples=150, deadline=None)
@hypothesis.given(ops)
def test_every_observation_has_exactly_one_existing_region(sequence):
    ab = Abstraction(2, buffer_size=3, dead_fraction=0.3)
    stored: dict[int, np.ndarray] = {}
    next_id = 0
    for op in sequence:
        if op[0] == "insert":
            stored[next_id] = np.array(op[1:])
            ab.insert(next_id, stored[next_id])
            next_id += 1
        elif op[0] == "delete" and stored:
            i = sorted(stored)[op[1] % len(stored)]
            ab.delete(i)
            del stored[i]
        elif op[0] == "split" and stored:
            region = ab.regions[op[1] % ab.n_regions]
            members = ab.members(region)
            k = min(op[2], len(members))
            ab.split(region, [members[j::k] for j in range(k)][: max(1, k - 1)])
        elif op[0] == "merge" and ab.n_regions >= 2:
            a, b = ab.regions[op[1] % ab.n_regions], ab.regions[op[2] % ab.n_regions]
            if a != b:
                ab.merge([a, b])
        # the invariant, after every operation
        assert sorted(ab.ids().tolist()) == sorted(stored)
        labels = ab.regions_of(sorted(stored)) if stored else np.array([], dtype=int)
        assert set(labels.tolist()) == set(ab.regions)  # every label names an existing region
        for r in ab.regions:  # ... and the regions partition the observations
            assert ab.size(r) == int((labels == r).sum()) == len(ab.members(r))
        assert sum(ab.size(r) for r in ab.regions) == len(stored)
        for o in stored.values():  # xi of a stored observation is the region of a point at 0
            nearest = ab.nearest(o)
            assert np.allclose(stored[nearest], o)
