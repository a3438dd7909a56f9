"""The validity state machines on constructed sightings (§9.7.1.2, Fig. 9.12; pure).

R drives along +x; o lies ahead of it. Each machine is shown T, F and ⊥ (a failed precondition)."""

from __future__ import annotations

import pytest

from swarm.affordance.validity import (
    PENDING,
    Liftable,
    Pullable,
    Pushable,
    Seizable,
    Sighting,
    ValidityConfig,
)
from swarm.errors import ConfigError

CFG = ValidityConfig()
REST = 0.09


def _run(machine, ticks) -> object:
    """Feed (x, gripper, lifted, ox, oz[, oy]) per 0.1-s tick; the first decision, or PENDING."""
    m = machine(CFG)
    for k, (x, grip, lifted, ox, oz, *oy) in enumerate(ticks):
        out = m.update(Sighting(0.1 * k, x, 0.0, 0.0, grip, lifted, ox, oy[0] if oy else 0.0, oz, REST))
        if out is not PENDING:
            return out
    return PENDING


def _approach(n=10, to=0.0):
    """R comes forward 0.5 m to x = `to` with its gripper open; o waits at to + 0.35."""
    return [(to - 0.05 * (n - k), "open", False, to + 0.35, REST) for k in range(n)]


def test_pushable_true_false_and_unknown():
    moving = _approach() + [(0.05 * k, "open", False, 0.35 + 0.05 * k, REST) for k in range(1, 6)]
    assert _run(Pushable, moving) is True
    stalled = _approach() + [(0.0, "open", False, 0.35, REST)] * 20
    assert _run(Pushable, stalled) is False
    short = [(-0.2 - 0.05 * (10 - k), "open", False, 0.35, REST) for k in range(11)]
    short += [(-0.2, "open", False, 0.35, REST)] * 20
    assert _run(Pushable, short) is None, "stopped 0.55 m short of it: not tested"
    backed_off = _approach() + [(-0.02 * k, "open", False, 0.35, REST) for k in range(1, 6)]
    assert _run(Pushable, backed_off) is None
    gripped = _approach() + [(0.0, "holding", False, 0.35, REST)]
    assert _run(Pushable, gripped) is None
    # standing still near it never starts a test
    assert _run(Pushable, [(0.0, "open", False, 0.35, REST)] * 40) is PENDING


def test_seizable_true_false_and_unknown():
    assert _run(Seizable, _approach() + [(0.0, "holding", False, 0.35, REST)]) is True
    closed_on_nothing = _approach() + [(0.0, "closed", False, 0.35, REST)] * 8
    assert _run(Seizable, closed_on_nothing) is False
    beside = [(0.0, "open", False, 0.35, REST, 0.5), (0.0, "closed", False, 0.35, REST, 0.5)]
    assert _run(Seizable, beside) is None, "closed with o near but not in the gripper"
    far = [(0.0, "open", False, 3.0, REST), (0.0, "closed", False, 3.0, REST)]
    assert _run(Seizable, far) is PENDING, "closing far from o is no test of o"


def _held(n=3):
    return [(0.0, "open", False, 0.3, REST), *[(0.0, "holding", False, 0.3, REST)] * n]


def test_liftable_true_false_and_unknown():
    assert _run(Liftable, _held() + [(0.0, "holding", True, 0.3, REST + 0.1)]) is True
    stays_down = _held() + [(0.0, "holding", True, 0.3, REST)] * 25
    assert _run(Liftable, stays_down) is False
    slips = _held() + [(0.0, "closed", True, 0.3, REST)] * 25
    assert _run(Liftable, slips) is False
    opened = _held() + [(0.0, "holding", True, 0.3, REST), (0.0, "open", True, 0.3, REST)]
    assert _run(Liftable, opened) is None
    empty = [(0.0, "closed", False, 0.3, REST), (0.0, "closed", True, 0.3, REST)]
    assert _run(Liftable, empty) is None, "raised without holding it"


def test_pullable_true_false_and_unknown():
    back = [(-0.05 * k, "holding", False, 0.3 - 0.05 * k, REST) for k in range(1, 9)]
    assert _run(Pullable, _held() + back) is True
    lost = [(-0.05 * k, "holding" if k < 3 else "closed", False, 0.3 - 0.05 * min(k, 2), REST)
            for k in range(1, 9)]
    assert _run(Pullable, _held() + lost) is False
    dragging_behind = [(-0.05 * k, "holding", False, 0.3 - 0.03 * k, REST) for k in range(1, 9)]
    assert _run(Pullable, _held() + dragging_behind) is False, "the object slid out of place"
    stops = [(-0.05, "holding", False, 0.25, REST), (-0.1, "holding", False, 0.2, REST),
             *[(-0.1 + 0.03 * k, "holding", False, 0.2 + 0.03 * k, REST) for k in range(1, 4)]]
    assert _run(Pullable, _held() + stops) is None, "drove forward again before 0.3 m"
    assert _run(Pullable, _held(30)) is PENDING, "holding still is no pull"
    empty = [(0.0, "open", False, 0.3, REST)] + [(-0.02 * k, "closed", False, 0.3, REST) for k in range(6)]
    assert _run(Pullable, empty) is None, "backed off with the jaws closed on nothing"


def test_a_robot_first_seen_with_closed_jaws_has_not_just_closed_them():
    """Machines made when a pair comes into view again: no seizable F, no liftable or pullable ⊥."""
    closed = [(0.0, "closed", False, 0.3, REST)] * 10
    assert _run(Seizable, closed) is PENDING
    assert _run(Liftable, [(0.0, "closed", True, 0.3, REST)] * 10) is PENDING
    assert _run(Pullable, [(-0.02 * k, "closed", False, 0.3, REST) for k in range(10)]) is PENDING


def test_a_started_test_times_out_as_unknown_and_bad_thresholds_are_named():
    """A pull that stops half-way (R holds o, 0.1 m back, then stands) is ⊥ after `timeout`."""
    cfg = ValidityConfig(timeout=1.0)
    m = Pullable(cfg)
    ticks = _held() + [(-0.05, "holding", False, 0.25, REST)] + [(-0.1, "holding", False, 0.2, REST)] * 30
    outs = [m.update(Sighting(0.1 * k, x, 0.0, 0.0, g, lifted, ox, 0.0, oz, REST))
            for k, (x, g, lifted, ox, oz) in enumerate(ticks)]
    decided = [(k, o) for k, o in enumerate(outs) if o is not PENDING]
    assert decided[0][1] is None and 0.1 * decided[0][0] == pytest.approx(0.4 + 1.0, abs=0.15)
    with pytest.raises(ConfigError, match="affordance.validity.zone_depth"):
        ValidityConfig(zone_depth=-1.0)
