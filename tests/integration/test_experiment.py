"""A tiny experiment end to end with real fleets, then resumed (it runs nothing new)."""

from __future__ import annotations

import csv
import json
import os
import signal
from pathlib import Path

import pytest

from swarm.experiment.runner import code_version
from tests.integration.conftest import CONFIGS, pids, swarm, swarm_bg, wait_for_files, wait_gone

pytestmark = pytest.mark.integration


def test_tiny_experiment_end_to_end_and_resume(tmp_path):
    exp = tmp_path / "tiny.toml"
    exp.write_text(f"""
[experiment]
name = "tiny"
scenario = "{CONFIGS / 'ctf1.toml'}"
seeds = 2
episodes = 1
max_sim_seconds = 200.0
compare = ["fast", "slow"]

[conditions.fast]
"robots.*.morphology.motor_speed" = 0.2

[conditions.slow]
"robots.*.morphology.motor_speed" = 0.1
""")
    out = tmp_path / "out"
    r = swarm("experiment", "run", str(exp), "--out", str(out), "--jobs", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4 runs made now, 0 finished earlier, 0 failed" in r.stdout
    for name in ("report.md", "summary.json", "runs.csv", "episodes.csv", "experiment.json",
                 "plots/time.png", "plots/reward_rate.png", "plots/base_share.png",
                 "plots/homogeneity.png"):
        assert (out / name).stat().st_size > 0, name
    with open(out / "runs.csv") as f:
        runs = list(csv.DictReader(f))
    assert sorted((x["condition"], x["seed"], x["status"]) for x in runs) == [
        ("fast", "1", "finished"), ("fast", "2", "finished"),
        ("slow", "1", "finished"), ("slow", "2", "finished")]
    with open(out / "episodes.csv") as f:
        eps = list(csv.DictReader(f))
    # the stop rule: every run ended at its robot's first delivery
    assert len(eps) == 4 and {e["episode"] for e in eps} == {"1"}
    for x in runs:
        match = [e for e in eps if (e["condition"], e["seed"]) == (x["condition"], x["seed"])]
        assert float(match[0]["end"]) == pytest.approx(float(x["sim_seconds"]), abs=0.11)
    s = json.loads((out / "summary.json").read_text())
    assert s["conditions"]["fast"]["finished"] == 2
    assert set(s["comparisons"]) >= {"reward_per_s", "mean_episode_time"}
    report = (out / "report.md").read_text()
    assert "Welch" in report and "![time](plots/time.png)" in report

    stamp = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/*/events.jsonl")}
    again = swarm("experiment", "run", str(exp), "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "0 runs made now, 4 finished earlier, 0 failed" in again.stdout
    assert {p: p.stat().st_mtime_ns for p in out.glob("runs/*/*/events.jsonl")} == stamp

    # the record names the code that made the runs; other code does not resume it silently
    code = code_version()
    if code is None:
        pytest.skip("not a git checkout: the code check has nothing to compare")
    record = json.loads((out / "experiment.json").read_text())
    assert record["code"] == code and f"Code: `{code['commit'][:10]}`" in (out / "report.md").read_text()
    record["code"] = {"commit": "0" * 40, "changes": None}
    (out / "experiment.json").write_text(json.dumps(record))
    refused = swarm("experiment", "run", str(exp), "--out", str(out))
    assert refused.returncode == 2 and refused.stdout.strip() == ""
    assert refused.stderr.strip().splitlines() == [refused.stderr.strip()]
    assert "was made by code 0000000000" in refused.stderr and "--mixed-code" in refused.stderr
    mixed = swarm("experiment", "run", str(exp), "--out", str(out), "--mixed-code")
    assert mixed.returncode == 0 and "0 runs made now, 4 finished earlier" in mixed.stdout
    assert json.loads((out / "experiment.json").read_text())["code"]["mixed"] is True
    assert "--mixed-code" in (out / "report.md").read_text()


def _children(pid: int) -> list[int]:
    out = []
    for task in (Path("/proc") / str(pid) / "task").iterdir():
        out += [int(c) for c in (task / "children").read_text().split()]
    return out


@pytest.mark.parametrize("engine", ["fleet", "inproc"])
def test_a_killed_runner_leaves_no_fleet_running(tmp_path, engine):
    """SIGKILL of `swarm experiment run` mid-run: its `swarm up` gets SIGTERM from the kernel
    (PR_SET_PDEATHSIG), stops its fleet (or its in-process run), writes its summary, and nothing
    of the run is left running."""
    exp = tmp_path / "long.toml"
    exp.write_text(f"""
[experiment]
name = "long"
scenario = "{CONFIGS / 'ctf1.toml'}"
seeds = 1
episodes = 100000
max_sim_seconds = 100000.0
engine = "{engine}"
[conditions.only]
""")
    out = tmp_path / "out"
    run = out / "runs" / "only" / "seed-1"
    proc = swarm_bg("experiment", "run", str(exp), "--out", str(out), "--jobs", "1")
    try:
        # woken by the run's files: its port is the runner's choice, so there is no message
        # to wait on before the world's `start` event is written
        events = run / "events.jsonl"
        wait_for_files(tmp_path, lambda: events.exists() and '"kind": "start"' in events.read_text(),
                       90, "the run's start", proc)
        ups = {f"up-{p}": p for p in _children(proc.pid)}
        fleet = pids(run) if engine == "fleet" else {}
        proc.kill()
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert len(ups) == 1 and set(fleet) == ({"router", "world", "r1"} if engine == "fleet" else set())
    alive = wait_gone({**ups, **fleet}, 30)
    assert not alive, f"left running: {alive}"
    s = json.loads((run / "summary.json").read_text())  # `swarm up` stopped cleanly
    assert s["interrupted"] and not s["completed"]


def test_resume_retries_a_failed_run_and_an_interrupted_one_adds_seeds_and_refuses_other_conditions(
        tmp_path):
    exp = tmp_path / "tiny.toml"
    text = f"""
[experiment]
name = "tiny"
scenario = "{CONFIGS / 'ctf1.toml'}"
seeds = 1
episodes = 2
max_sim_seconds = 400.0
[conditions.only]
"robots.*.morphology.motor_speed" = 0.2
"""
    exp.write_text(text)
    out = tmp_path / "out"
    runs = out / "runs" / "only"

    def started(seed):
        ev = runs / f"seed-{seed}" / "events.jsonl"
        return lambda: ev.exists() and '"kind": "start"' in ev.read_text()

    # 1. seed 1's `swarm up` dies (SIGKILL): the runner records it as failed and goes on to seed 2
    proc = swarm_bg("experiment", "run", str(exp), "--out", str(out), "--jobs", "1", "--seeds", "2")
    try:
        wait_for_files(tmp_path, started(1), 90, "seed 1's start", proc)
        [up] = _children(proc.pid)
        os.kill(up, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, stdout + stderr
    assert "1 runs made now, 0 finished earlier, 1 failed" in stdout
    assert json.loads((runs / "seed-1" / "failed.json").read_text())["exit_code"] == -signal.SIGKILL
    assert (runs / "seed-2" / "summary.json").exists()
    # 2. the next run retries it, keeping the failed attempt aside
    r = swarm("experiment", "run", str(exp), "--out", str(out), "--jobs", "1", "--seeds", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 runs made now, 1 finished earlier, 0 failed" in r.stdout
    assert (runs / "seed-1.failed-1" / "failed.json").exists()
    assert not (runs / "seed-1" / "failed.json").exists()
    # 3. more seeds: the runner is killed during seed 3 (an interrupted experiment) ...
    proc = swarm_bg("experiment", "run", str(exp), "--out", str(out), "--jobs", "1", "--seeds", "3")
    try:
        wait_for_files(tmp_path, started(3), 90, "seed 3's start", proc)
        ups = {f"up-{p}": p for p in _children(proc.pid)}
        proc.kill()
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not wait_gone(ups, 60)
    # ... and resumed: only seed 3 runs again
    r = swarm("experiment", "run", str(exp), "--out", str(out), "--jobs", "1", "--seeds", "3")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 runs made now, 2 finished earlier, 0 failed" in r.stdout
    assert (runs / "seed-3.failed-1").is_dir() and (runs / "seed-3" / "summary.json").exists()
    with open(out / "runs.csv") as f:
        assert sorted((x["seed"], x["status"]) for x in csv.DictReader(f)) == [
            ("1", "finished"), ("2", "finished"), ("3", "finished")]
    # 4. other conditions in the same directory are refused, and nothing runs
    exp.write_text(text.replace("motor_speed\" = 0.2", "motor_speed\" = 0.1"))
    before = sorted(p.name for p in runs.iterdir())
    r = swarm("experiment", "run", str(exp), "--out", str(out), "--seeds", "3")
    assert r.returncode == 2 and "with other conditions; use another --out" in r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert sorted(p.name for p in runs.iterdir()) == before
