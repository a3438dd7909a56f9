"""`swarm bench soak`, short, as a smoke test with loose bounds (the endurance figures come from the
hour-long run the README reports, never from a timed test)."""

from __future__ import annotations

import json

import pytest

from tests.integration.conftest import CONFIGS, swarm

pytestmark = pytest.mark.integration


def test_a_short_soak_records_latency_and_memory_of_every_process(tmp_path):
    out = tmp_path / "soak.json"
    r = swarm("bench", "soak", str(CONFIGS / "ctf1.toml"), "--wall-seconds", "15", "--sample-every", "1",
              "--run-dir", str(tmp_path / "run"), "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads(out.read_text())
    lat = res["latency_ms"]
    assert lat["latency_n"] >= 100  # about one command per 0.1 s of the realtime run
    assert 0 < lat["latency_p50_ms"] <= lat["latency_p99_ms"] <= lat["latency_max_ms"] < 2000
    # the world applies each robot's answer to the perception it just sent, not the one before
    # (it waits for the period's end between the two): a stale command is the exception
    assert lat["applied_commands"] >= 100 and lat["stale_commands"] < 0.2 * lat["applied_commands"]
    assert "answered an older perception" in r.stdout
    assert set(res["memory"]) == {"router", "world", "r1"}
    for m in res["memory"].values():
        assert len(m["samples"]) >= 5 and m["baseline_mb"] > 10
        assert abs(m["growth_pct"]) < 200
    assert "control-loop latency" in r.stdout


def test_echo_processes_answer_every_tick_through_a_real_router(tmp_path):
    out = tmp_path / "echo.json"
    r = swarm("bench", "echo", "--processes", "1,3", "--seconds", "2", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    rows = json.loads(out.read_text())
    assert [row["processes"] for row in rows] == [1, 3]
    for row in rows:
        # every tick's payload went to every process and came back (stale ones were late, not lost)
        assert row["ticks"] == 20
        assert row["answers"] + row["stale"] >= 0.9 * row["ticks"] * row["processes"]
        assert row["complete_ticks"] >= 15
        assert 0 < row["all_p50_ms"] <= row["all_p99_ms"] <= row["all_max_ms"] < 1000
        assert row["all_p50_ms"] <= row["last_p50_ms"]


def test_echo_rejects_a_bad_count_in_one_line():
    r = swarm("bench", "echo", "--processes", "2,x")
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    assert err == ["error: --processes: '2,x' is not a comma-separated list of integers"]
