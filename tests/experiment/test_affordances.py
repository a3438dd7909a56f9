"""Tab. 9.6 from affordance tables (swarm/experiment/affordances.py, pure but for the run files)."""

from __future__ import annotations

import json

import pytest

from swarm.affordance.table import AFFORDANCES, AffordanceTable
from swarm.errors import SwarmError
from swarm.experiment.affordances import (
    TAB_9_6,
    aggregate,
    compare,
    describe,
    report,
    table_lines,
    thesis_components,
)


def _table(big: int = 12) -> AffordanceTable:
    """me and like built alike, seen on the same eight small objects (thin ones, even ids, seized,
    lifted and pulled; all pushed); like also on `big` big objects that offer it nothing; unlike
    pushes none of the small ones."""
    t = AffordanceTable()
    for o in range(8):
        thin = o % 2 == 0
        for a, v in zip(AFFORDANCES, (thin, thin, True, thin)):
            t.record("me", o, a, v)
            t.record("like", o, a, v)
        for a, v in zip(AFFORDANCES, (thin, thin, False, thin)):
            t.record("unlike", o, a, v)
    for o in range(8, 8 + big):
        for a in AFFORDANCES:
            t.record("like", o, a, False)
    return t


def test_robots_are_compared_on_the_objects_both_were_seen_exploring():
    nets, d = compare(_table(), "me", (0.5,))
    assert d["like"]["objects"] == (8, 8) and d["like"]["shared"] == 8
    assert d["like"]["d_an"][0.5] == pytest.approx(0.0)
    assert d["unlike"]["d_an"][0.5] > 0.0
    # the networks returned are each robot's from all its rows (Figs. 9.13-9.15)
    assert set(nets) == {"me", "like", "unlike"}
    assert ("seizable", "pushable") in nets["like"].edges
    assert ("seizable", "pushable") not in nets["me"].edges


def test_the_other_reading_learns_every_network_from_all_its_robots_rows():
    _, d = compare(_table(), "me", (0.5,), objects="own")
    assert d["like"]["objects"] == (8, 20) and d["like"]["shared"] == 8
    assert d["like"]["d_an"][0.5] > d["unlike"]["d_an"][0.5], "like's big objects make it look unlike"
    with pytest.raises(SwarmError, match="objects must be one of"):
        compare(_table(), "me", objects="all")


def test_a_robot_sharing_no_object_has_no_distance():
    t = _table()
    t.record("stranger", 50, "pushable", True)
    _, d = compare(t, "me", (0.5,))
    assert d["stranger"]["objects"] == (0, 0)
    assert d["stranger"]["d_an"][0.5] != d["stranger"]["d_an"][0.5]  # nan


def test_the_lines_of_a_table_give_its_robots_their_networks_and_the_distances():
    t = _table()
    t.record("unlike", 0, "liftable", None)
    head, lines, dist = table_lines(t, "me", (0.1, 0.5))
    assert head == "robots in its table: like, me, unlike"
    assert lines[:3] == ["  like: 20 objects explored, 20 in the table, 0 tests unknown",
                         "  me: 8 objects explored, 8 in the table, 0 tests unknown",
                         "  unlike: 8 objects explored, 8 in the table, 1 tests unknown"]
    nets, expected = compare(t, "me", (0.1, 0.5))
    assert dist == expected
    at = lines.index("  network of me:")
    assert lines[at + 1:at + 5] == [f"    {line}" for line in describe(nets["me"])]
    assert lines[-2:] == [
        "  D(me, like) on 8 / 8 objects (shared): D_struct 0, D_param 0.000; eta 0.1: 0.000  "
        "eta 0.5: 0.000",
        "  D(me, unlike) on 8 / 8 objects (shared): D_struct 0, D_param 0.800; eta 0.1: 0.720  "
        "eta 0.5: 0.400"]
    assert "objects (own)" in table_lines(t, "me", (0.5,), objects="own")[1][-1]


def test_a_table_without_rows_of_its_owner_has_no_networks_nor_distances():
    head, lines, dist = table_lines(_table(), "stranger")
    assert head == "robots in its table: like, me, unlike" and len(lines) == 3 and dist is None


def test_tab_9_6_implies_its_components():
    (s12, p12), (s13, p13) = thesis_components()
    assert s12 == pytest.approx(0.0, abs=0.01) and p12 == pytest.approx(0.456, abs=0.01)
    assert s13 == pytest.approx(4.0, abs=0.01) and p13 == pytest.approx(3.38, abs=0.01)
    for e, (d12, d13) in TAB_9_6.items():
        assert e * s12 + (1 - e) * p12 == pytest.approx(d12, abs=0.01)
        assert e * s13 + (1 - e) * p13 == pytest.approx(d13, abs=0.01)


def _runs(tmp_path, n: int = 3):
    for seed in range(1, n + 1):
        kdir = tmp_path / "runs" / "explore" / f"seed-{seed}" / "knowledge"
        kdir.mkdir(parents=True)
        data = {"robot": "me", "controller": {"affordances": _table(big=10 + seed).to_dict()}}
        (kdir / "me.json").write_text(json.dumps(data))
    return tmp_path


def test_the_report_gives_tab_9_6_the_table_sizes_and_the_learned_edges(tmp_path):
    result = aggregate(_runs(tmp_path), "me", (0.1, 0.5))
    assert [len(pr["distances"]) for pr in result["runs"]] == [2, 2, 2]
    assert result["sizes"] == {"like": [19, 20, 21], "me": [8, 8, 8], "unlike": [8, 8, 8]}
    assert result["edges"]["me"]["seizable>liftable"] == 3
    assert result["nearer"][0.5] == (3, 3), "on shared objects like is nearer in every run"
    md, csv = report(result)
    assert "| 0.5 | me, like | 0 (n = 3) |" in md.replace("0 [0, 0]", "0")
    assert "| 0.1 | me, unlike |" in md and "| 4.00 | 3.38 | 3.45 |" in md
    assert "| like | 20 [" in md and "| 19-21 | 8 [8, 8] (n = 3) |" in md
    assert "## Learned structures" in md and "seizable → liftable (3)" in md
    header, first = csv.splitlines()[:2]
    assert header.startswith("condition,seed,robot,objects,rows_me,rows_other,shared,d_struct")
    assert first.startswith("explore,1,like,shared,8,19,8,0,0,")
    own = aggregate(tmp_path, "me", (0.5,), objects="own")
    assert own["nearer"][0.5] == (0, 3), "each from its own rows, unlike comes out nearer"
    assert "all of its robot's rows (`--objects own`)" in report(own)[0]
