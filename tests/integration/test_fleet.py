"""Whole fleets as real processes: embedded router, PyBullet world, one process per robot."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest

from swarm.protocol import Command
from swarm.robot import checkpoint
from tests.integration.conftest import (
    CONFIGS,
    events,
    pids,
    summary,
    swarm,
    swarm_bg,
    wait_for_files,
    watching_status,
    without_wall,
)

pytestmark = pytest.mark.integration

CTF1 = str(CONFIGS / "ctf1.toml")


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory):
    """ctf1, seed 3, 90 simulated seconds in lockstep, no disturbance."""
    rd = tmp_path_factory.mktemp("clean")
    r = swarm("up", CTF1, "--seed", "3", "--sim-seconds", "90", "--run-dir", str(rd), "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    return rd, r


def test_scripted_robot_delivers_within_bounded_time(clean_run):
    rd, r = clean_run
    delivered = [e for e in events(rd) if e["kind"] == "delivered"]
    assert delivered, "no delivery within 90 simulated seconds"
    assert delivered[0]["robot"] == "r1" and delivered[0]["base"] == "yellow"
    s = summary(rd)
    assert s["completed"] and s["deliveries"]["total"] == len(delivered)
    assert s["deliveries"]["per_base"]["yellow"] == len(delivered)
    assert abs(s["sim_seconds"] - 90.0) < 1e-6 and s["ticks"] == 900
    assert (rd / "arena.png").stat().st_size > 1000
    assert (rd / "config.toml").exists() and (rd / "logs" / "robot-r1.log").exists()
    assert "deliveries:" in r.stdout and str(rd / "summary.json") in r.stdout


def test_same_seed_gives_identical_events(clean_run, tmp_path):
    rd, _ = clean_run
    r = swarm("up", CTF1, "--seed", "3", "--sim-seconds", "90", "--run-dir", str(tmp_path),
              "--quiet")
    assert r.returncode == 0, r.stderr
    a, b = without_wall(events(rd)), without_wall(events(tmp_path))
    assert len(a) > 3
    assert a == b


def test_other_seed_gives_other_events(clean_run, tmp_path):
    rd, _ = clean_run
    r = swarm("up", CTF1, "--seed", "4", "--sim-seconds", "90", "--run-dir", str(tmp_path),
              "--quiet")
    assert r.returncode == 0, r.stderr
    assert without_wall(events(rd)) != without_wall(events(tmp_path))


def test_fleets_started_at_once_without_listen_get_routers_of_their_own(clean_run, tmp_path):
    # both find 7447 free and pick it; the one whose router loses the bind takes a free port
    # (before: it waited for "a router on 7447", found the other fleet's, and its processes
    # joined that fleet's bus)
    rd, _ = clean_run
    runs = [tmp_path / f"run{k}" for k in range(3)]
    procs = [swarm_bg("up", CTF1, "--seed", "3", "--sim-seconds", "90", "--run-dir", str(d),
                      "--quiet") for d in runs]
    for p in procs:
        out, err = p.communicate(timeout=240)
        assert p.returncode == 0, out + err
    assert len({summary(d)["router"] for d in runs}) == 3
    for d in runs:
        assert summary(d)["router_restarts"] == 0
        assert without_wall(events(d)) == without_wall(events(rd))


def test_sigkilled_robot_is_restarted(tmp_path, endpoint):
    proc = swarm_bg("up", CTF1, "--seed", "3", "--wall-seconds", "12", "--run-dir", str(tmp_path),
                    "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.restarts == 0)
            # `swarm status` sees the live fleet through the same router
            st = swarm("status", "--connect", endpoint, "--fleet", "ctf1")
            assert st.returncode == 0, st.stderr
            assert "world" in st.stdout and "r1" in st.stdout
            pid = pids(tmp_path)["r1"]
            killed_at = time.time()
            os.kill(pid, signal.SIGKILL)
            statuses.wait(lambda k, st: st.restarts == 1)  # the new process is running
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    evs = events(tmp_path)
    restart = [e for e in evs if e["kind"] == "restart"]
    assert len(restart) == 1 and restart[0]["robot"] == "r1"
    assert restart[0]["detail"]["exit_code"] == -signal.SIGKILL
    assert restart[0]["wall"] - killed_at < 1.0, "supervisor noticed the death too late"
    kinds = [e["kind"] for e in evs if e["robot"] == "r1"]
    assert "robot_lost" in kinds and "robot_joined" in kinds
    assert kinds.index("robot_lost") < kinds.index("robot_joined")
    # lockstep: the clock stood still while the robot was restarted
    lost = next(e for e in evs if e["kind"] == "robot_lost")
    joined = next(e for e in evs if e["kind"] == "robot_joined")
    assert lost["tick"] == joined["tick"]
    s = summary(tmp_path)
    assert s["completed"] and s["restarts"]["r1"] == 1


def test_malformed_payloads_are_counted_and_change_nothing(clean_run, tmp_path, endpoint):
    """Garbage on a cmd key and a perception key: dropped and counted; the run is unchanged."""
    rd, _ = clean_run
    proc = swarm_bg("up", CTF1, "--seed", "3", "--wall-seconds", "10", "--run-dir", str(tmp_path),
                    "--listen", endpoint, "--quiet")
    bad = [b"\xc1", b"not msgpack at all",
           bytes.fromhex("82a474797065a3636d64a17603"),  # {"type": "cmd", "v": 3}: no such version
           bytes.fromhex("81a474797065c0")]  # {"type": nil}
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: True)
            cmd_pub = node.publisher(node.keys.cmd("r1"), lossless=True)
            perc_pub = node.publisher(node.keys.perception("r1"), lossless=True)
            ghost = node.publisher(node.keys.cmd("ghost"), lossless=True)
            for payload in bad:
                cmd_pub.put_raw(payload)
                perc_pub.put_raw(payload)
            ghost.put(Command(tick=0))
            cmd_pub.put(Command(tick=10**9, motor=(-1.0, 1.0)))  # a tick nobody has seen
            statuses.wait(lambda k, st: st.dropped == len(bad))
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    s = summary(tmp_path)
    assert s["dropped_messages"]["world"] == len(bad)
    assert s["dropped_messages"]["robots"]["r1"] == len(bad)
    assert s["dropped_messages"]["unknown_robot_cmds"] == 1
    assert s["dropped_messages"]["future_tick_cmds"] == 1
    assert s["restarts"]["r1"] == 0 and s["late_commands"]["total"] == 0
    # Same seed in lockstep: the disturbed run's events equal the clean run's up to its end.
    clean = [e for e in without_wall(events(rd)) if e["kind"] != "end"]
    horizon = max(e["tick"] for e in clean)
    disturbed = [e for e in without_wall(events(tmp_path))
                 if e["kind"] != "end" and e["tick"] <= horizon]
    assert s["ticks"] > horizon, "the disturbed run was too short to compare"
    assert disturbed == clean
    assert "dropped malformed message on swarm/ctf1/robot/r1/cmd" in \
        (tmp_path / "logs" / "world.log").read_text()


def test_three_base_fleet_runs(tmp_path):
    r = swarm("up", str(CONFIGS / "ctf3.toml"), "--sim-seconds", "30", "--run-dir", str(tmp_path),
              "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    s = summary(tmp_path)
    assert set(s["deliveries"]["per_robot"]) == {"r1", "r2", "r3", "r4", "b1", "b2"}
    assert s["ticks"] == 300 and s["late_commands"]["total"] == 0
    starts = [e for e in events(tmp_path) if e["kind"] == "start"]
    assert starts and starts[0]["detail"]["robots"] == 6




def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie still answers kill(0); it is gone for our purpose once it is not running
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_ctrl_c_stops_everything_without_orphans(tmp_path, endpoint):
    proc = swarm_bg("up", str(CONFIGS / "ctf3.toml"), "--wall-seconds", "120", "--run-dir",
                    str(tmp_path), "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf3", None) as (node, statuses):
            for rid in ("r1", "r2", "r3", "r4", "b1", "b2"):
                statuses.wait(lambda k, st, rid=rid: st.id == rid)
        started = list(pids(tmp_path).values())
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, out + err
    assert [p for p in started if _pid_alive(p)] == []
    s = summary(tmp_path)
    assert s["interrupted"] and not s["completed"]
    assert "run interrupted" in out


def test_robot_that_may_not_restart_fails_the_run(tmp_path, endpoint):
    cfg = tmp_path / "never.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text().replace(
        'target_base = "yellow"', 'target_base = "yellow"\nrestart = "never"'))
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--sim-seconds", "900", "--run-dir", str(rd), "--listen",
                    endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: True)
            os.kill(pids(rd)["r1"], signal.SIGKILL)
            out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, out + err
    s = summary(rd)
    assert any("robot r1 exited with code -9" in f for f in s["failures"])
    assert "failure:" in out


def test_realtime_fleet_runs_at_wall_clock_pace(tmp_path):
    r = swarm("up", CTF1, "--realtime", "--wall-seconds", "4", "--run-dir", str(tmp_path),
              "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    s = summary(tmp_path)
    assert s["clock"] == "realtime" and s["completed"]
    # never ahead of the wall clock, and not stalled either
    assert 0.25 * s["wall_seconds"] < s["sim_seconds"] <= s["wall_seconds"] * 1.05 + 0.2


def test_sigterm_to_supervisor_stops_cleanly_with_a_summary(tmp_path, endpoint):
    proc = swarm_bg("up", CTF1, "--wall-seconds", "120", "--run-dir", str(tmp_path),
                    "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: True)
        started = list(pids(tmp_path).values())
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, out + err
    assert [p for p in started if _pid_alive(p)] == []
    s = summary(tmp_path)
    assert s["interrupted"] and s["exit_codes"]["r1"] == [0] and s["exit_codes"]["world"] == [0]
    assert events(tmp_path)[-1]["kind"] == "end"


def test_learning_robot_continues_from_its_checkpoint_after_sigkill(tmp_path, endpoint):
    cfg = tmp_path / "learn.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text().replace(
        'controller = "scripted"', 'controller = "learning"\ncheckpoint_period = 2.0'))
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--wall-seconds", "40", "--run-dir", str(rd), "--listen",
                    endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.extra.get("experience", 0) >= 8, timeout=90)
            pid = pids(rd)["r1"]
            os.kill(pid, signal.SIGKILL)
            # what the restarted robot reads: the newest good checkpoint (the previous one if
            # the kill fell between the two renames of a write)
            saved = checkpoint.load(rd / "knowledge" / "r1.json", "r1").data
            strategy = saved["controller"]["strategies"][0]
            saved_experience = len(strategy["labels"])
            saved_regions = len(set(strategy["labels"]))
            _, after = statuses.wait(lambda k, st: st.restarts == 1, timeout=90)
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert saved_experience >= 5
    assert after.extra["experience"] >= saved_experience
    assert after.extra["regions"] >= 1 and saved_regions >= 1
    assert proc.returncode == 0


def ckpt_t(path: Path) -> float:
    """The simulated time of the checkpoint at `path` (-1 while there is none; writes are atomic)."""
    try:
        return float(json.loads(path.read_text())["t"])
    except (OSError, ValueError, KeyError):
        return -1.0


def test_a_robot_answers_what_it_has_learned_on_the_bus(tmp_path, endpoint):
    """`swarm status --knowledge r1`: the robot's queryable answers its last checkpoint (the
    bytes of knowledge/r1.json when it made it), checked as a checkpoint file is."""
    cfg = tmp_path / "learning.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text().replace(
        'controller = "scripted"', 'controller = "learning"\nskills = "scripted"', 1))
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--sim-seconds", "100000", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    try:
        ckpt = rd / "knowledge" / "r1.json"
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        # the first checkpoint falls at t = 0; wait for one with something learned in it
        wait_for_files(ckpt.parent, lambda: ckpt_t(ckpt) >= 10.0, 120,
                       "a checkpoint at t >= 10 s", proc)
        out = tmp_path / "k.json"
        r = swarm("status", "--connect", endpoint, "--knowledge", "r1", "--json", str(out))
        assert r.returncode == 0, r.stdout + r.stderr
        data = json.loads(out.read_text())
        assert data["robot"] == "r1" and data["format"] == "swarm.robot.knowledge"
        assert data["t"] >= 10.0 and data["controller"]["strategies"]
        assert "robot r1 (fleet ctf1): knowledge at t =" in r.stdout and "regions" in r.stdout
        r = swarm("status", "--connect", endpoint, "--knowledge", "r9", "--wait", "0.5")
        assert r.returncode == 1 and "robot 'r9' did not answer" in r.stderr
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=120)
    # the last reply was an earlier checkpoint of the same run: same robot, not later than the end
    assert data["t"] <= json.loads((rd / "knowledge" / "r1.json").read_text())["t"]


def test_bench_fleet_runs_learning_robots_and_reports_their_cpu_and_memory(tmp_path):
    out = tmp_path / "bench.json"
    r = swarm("bench", "fleet", CTF1, "--robots", "2", "--sim-seconds", "30", "--controller", "learning",
              "--skills", "scripted", "--imitation", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    [row] = json.loads(out.read_text())
    assert row["robots"] == 2 and row["ok"] and row["late"] == 0
    # measured, not asserted as speeds: present, and what a live Python process has
    assert row["robot_cpu_ms_per_tick"] > 0 and row["world_cpu_ms_per_tick"] > 0
    assert row["robot_rss_mb"] > 20 and row["world_rss_mb"] > 20
    assert "controller learning" in r.stdout and "robot CPU" in r.stdout
    bad = swarm("bench", "fleet", CTF1, "--robots", "1", "--controller", "bogus")
    assert bad.returncode == 2 and "robots[0].controller: 'bogus' is not allowed" in bad.stderr
    assert bad.stderr.strip().splitlines() == [bad.stderr.strip()]
