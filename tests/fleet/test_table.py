"""The status table shows what imitating robots did (§8: attempts, traces, imports)."""

from __future__ import annotations

from rich.console import Console

from swarm.fleet.supervisor import imitation_cell
from swarm.fleet.table import IMITATION, status_table
from swarm.protocol import RobotStatus


def _status(rid: str, extra: dict) -> RobotStatus:
    return RobotStatus(rid, 10, 1.0, "learning", "approach_object", 2, -5.0, extra=extra)


def test_imitation_cell_reads_the_counters_or_stays_empty():
    extra = {"imitation_attempts": 4.0, "imitation_traces": 7.0, "imitation_interactions": 3.0}
    assert imitation_cell(extra) == "4/7/3"
    assert imitation_cell({"regions": 2.0}) == ""


def _text(table) -> str:
    console = Console(width=200, record=True)
    console.print(table)
    return console.export_text()


def test_status_table_has_an_imitation_column_only_when_a_robot_imitates():
    alive = [("world", "world"), ("robot", "r1"), ("robot", "r2")]
    plain = _text(status_table(alive, {"r1": _status("r1", {}), "r2": _status("r2", {})}))
    assert "imitation" not in plain
    statuses = {"r1": _status("r1", {"imitation_attempts": 4.0, "imitation_traces": 7.0,
                                     "imitation_interactions": 3.0}), "r2": _status("r2", {})}
    text = _text(status_table(alive, statuses))
    assert IMITATION.split(":")[0] in text and "4/7/3" in text
