"""Faults survived with real processes (issue 8): damaged and unwritable knowledge checkpoints."""

from __future__ import annotations

import json
import os
import signal

import pytest

from tests.integration.conftest import CONFIGS, pids, swarm_bg, wait_for_files, wait_gone, watching_status

pytestmark = pytest.mark.integration


def _learning_config(tmp_path):
    cfg = tmp_path / "learn.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text().replace(
        'controller = "scripted"', 'controller = "learning"\ncheckpoint_period = 2.0'))
    return cfg


def _stop_between_writes(pid: int, ckpt) -> None:
    """SIGSTOP the robot at a moment when it is not writing its checkpoint: no temporary file,
    and the checkpoint in place (not between its two renames). Stopped mid-write, it is let go
    on until the write is done (woken by the file system) and stopped again."""
    def idle() -> bool:
        return ckpt.exists() and not ckpt.with_name(ckpt.name + ".tmp").exists()

    for _ in range(20):
        os.kill(pid, signal.SIGSTOP)
        if idle():
            return
        os.kill(pid, signal.SIGCONT)
        wait_for_files(ckpt.parent, idle, 30, "the checkpoint write to finish")
    raise AssertionError("the robot was writing its checkpoint every time it was stopped")


def test_a_corrupt_checkpoint_falls_back_to_the_previous_good_one(tmp_path, endpoint):
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(_learning_config(tmp_path)), "--wall-seconds", "30", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    ckpt = rd / "knowledge" / "r1.json"
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.extra.get("experience", 0) >= 8 and st.t > 6, timeout=90)
            pid = pids(rd)["r1"]
            _stop_between_writes(pid, ckpt)  # no checkpoint is written while we damage it
            prev = json.loads((rd / "knowledge" / "r1.json.prev").read_text())
            text = ckpt.read_text()
            ckpt.write_text(text[: len(text) // 2])  # truncated, as by a crash mid-write elsewhere
            os.kill(pid, signal.SIGKILL)
            _, after = statuses.wait(lambda k, st: st.restarts == 1, timeout=90)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert after.extra["checkpoint_fallbacks"] == 1.0
    # it continued from the previous checkpoint's knowledge, not from nothing
    assert after.extra["experience"] >= len(prev["controller"]["strategies"][0]["labels"]) >= 1
    log = (rd / "logs" / "robot-r1.log").read_text()
    assert "continuing from the previous checkpoint" in log and "cannot read checkpoint" in log


def test_a_failed_checkpoint_write_keeps_the_old_one_and_is_reported(tmp_path, endpoint):
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(_learning_config(tmp_path)), "--wall-seconds", "20", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    ckpt = rd / "knowledge" / "r1.json"
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: ckpt.exists() and st.t > 3, timeout=90)
            pid = pids(rd)["r1"]
            _stop_between_writes(pid, ckpt)  # not while it writes that very path
            (rd / "knowledge" / "r1.json.tmp").mkdir()  # every further write fails, as on a full disk
            kept = ckpt.read_bytes()
            os.kill(pid, signal.SIGCONT)
            _, st = statuses.wait(lambda k, st: st.extra.get("checkpoint_failures", 0) >= 2, timeout=60)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err  # the robot kept running
    assert ckpt.read_bytes() == kept
    assert json.loads(kept)["checksum"]
    assert "the previous checkpoint is kept" in (rd / "logs" / "robot-r1.log").read_text()


def test_a_fleet_keeps_delivering_under_random_bytes_on_every_key(tmp_path, endpoint):
    """Random payloads on every key the fleet uses (perception, command, status, knowledge, events,
    truth, and a robot nobody knows) while it runs: dropped and counted, nothing restarts, the
    robot still delivers."""
    import threading

    import numpy as np

    rd = tmp_path / "run"
    proc = swarm_bg("up", str(CONFIGS / "ctf1.toml"), "--seed", "3", "--wall-seconds", "20",
                    "--run-dir", str(rd), "--listen", endpoint, "--quiet")
    stop = threading.Event()
    sent = [0]
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: True)
            k = node.keys
            pubs = [node.publisher(key, lossless=False) for key in (
                k.perception("r1"), k.cmd("r1"), k.status("r1"), k.knowledge("r1"), k.events(), k.truth(),
                k.cmd("ghost"), k.perception("ghost"))]
            rng = np.random.default_rng(0)

            def noise():
                while not stop.is_set():
                    for pub in pubs:
                        pub.put_raw(rng.bytes(int(rng.integers(0, 300))))
                        sent[0] += 1
                    stop.wait(0.005)

            t = threading.Thread(target=noise, daemon=True)
            t.start()
            out, err = proc.communicate(timeout=120)
            stop.set()
            t.join(5)
    finally:
        stop.set()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    s = json.loads((rd / "summary.json").read_text())
    assert sent[0] > 1000
    assert s["deliveries"]["total"] >= 1
    assert s["restarts"]["r1"] == 0
    assert s["dropped_messages"]["world"] > 100 and s["dropped_messages"]["robots"]["r1"] > 100


def test_a_hung_robot_is_waited_for_reported_late_and_restarted(tmp_path, endpoint):
    """SIGSTOP of a robot: the lockstep deadline keeps the world stepping (late commands), and
    past its hang_limit the supervisor kills and restarts it; the run completes."""
    cfg = tmp_path / "hang.toml"
    text = (CONFIGS / "ctf1.toml").read_text()
    text = text.replace('clock = "lockstep"', 'clock = "lockstep"\nlockstep_deadline = 0.1')
    cfg.write_text(text.replace('controller = "scripted"', 'controller = "scripted"\nhang_limit = 3.0'))
    rd = tmp_path / "run"
    # wall seconds, not simulated ones: an idle machine runs 60 simulated seconds of ctf1 in 1.6 s,
    # before this test's client has even subscribed
    proc = swarm_bg("up", str(cfg), "--wall-seconds", "20", "--run-dir", str(rd), "--listen", endpoint,
                    "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.t > 2, timeout=90)
            os.kill(pids(rd)["r1"], signal.SIGSTOP)
            _, after = statuses.wait(lambda k, st: st.restarts == 1, timeout=90)
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    evs = [json.loads(line) for line in (rd / "events.jsonl").read_text().splitlines()]
    kinds = [e["kind"] for e in evs]
    assert "late" in kinds and "hung" in kinds and "restart" in kinds
    assert kinds.index("late") < kinds.index("hung") < kinds.index("restart")
    hung = evs[kinds.index("hung")]
    assert hung["robot"] == "r1" and hung["detail"]["late_seconds"] > 3.0
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["hangs"]["r1"] == 1 and s["restarts"]["r1"] == 1
    assert s["late_commands"]["total"] >= 10


def test_a_killed_world_is_restarted_from_its_snapshot_and_the_run_completes(tmp_path, endpoint):
    """SIGKILL of the world: the supervisor restarts it from world_state.json; the robot keeps its
    process and knowledge and goes on when perception returns; the gap is an event."""
    cfg = tmp_path / "w.toml"
    text = _learning_config(tmp_path).read_text()
    cfg.write_text(text.replace('clock = "lockstep"', 'clock = "lockstep"\nsnapshot_every = 20'))
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--wall-seconds", "30", "--run-dir", str(rd), "--listen", endpoint,
                    "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            _, before = statuses.wait(lambda k, st: st.t > 30, timeout=120)
            snap = json.loads((rd / "world_state.json").read_text())
            os.kill(pids(rd)["world"], signal.SIGKILL)
            _, after = statuses.wait(lambda k, st: st.t > before.t + 20, timeout=120)
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    assert snap["format"] == "swarm.world.state" and snap["sim"]["tick"] > 0
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["sim_seconds"] > after.t - 1
    assert s["world_restarts"] == 1 and s["restarts"]["r1"] == 0
    evs = [json.loads(line) for line in (rd / "events.jsonl").read_text().splitlines()]
    restart = next(e for e in evs if e["kind"] == "restart" and e["detail"].get("world"))
    resumed = next(e for e in evs if e["kind"] == "world_resumed")
    assert resumed["tick"] == restart["detail"]["resume_tick"]
    assert 0 < resumed["detail"]["lost_ticks"] <= 20 + 10 + 20  # snapshot period, truth period, slack
    ticks = [e["tick"] for e in evs if e["kind"] not in ("restart",)]
    assert ticks == sorted(ticks), "time runs on for the robots after the restart"
    assert after.restarts == 0 and after.extra["experience"] >= before.extra["experience"]


def test_a_killed_router_is_restarted_and_every_session_reconnects(tmp_path, endpoint):
    """SIGKILL of the router: the supervisor restarts it on the same endpoint; the world, the robot
    and the supervisor reconnect by themselves and the run completes, delivering after it."""
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(CONFIGS / "ctf1.toml"), "--wall-seconds", "30", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            _, before = statuses.wait(lambda k, st: st.t > 20, timeout=120)
            os.kill(pids(rd)["router"], signal.SIGKILL)
            # this client reconnects too: statuses arrive again, from later in the run
            _, after = statuses.wait(lambda k, st: st.t > before.t + 30, timeout=120)
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["sim_seconds"] > after.t - 1
    assert s["router_restarts"] == 1 and s["world_restarts"] == 0 and s["restarts"]["r1"] == 0
    evs = [json.loads(line) for line in (rd / "events.jsonl").read_text().splitlines()]
    restart = next(e for e in evs if e["kind"] == "restart" and e["detail"].get("router"))
    assert any(e["kind"] == "delivered" and e["tick"] > restart["tick"] for e in evs)
    assert after.restarts == 0


def test_a_killed_supervisor_leaves_no_process_behind(tmp_path, endpoint):
    """SIGKILL of `swarm up` itself: router, world and robots get SIGTERM from the kernel
    (PR_SET_PDEATHSIG) and exit; none is left running (the router once hung in its close)."""
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(CONFIGS / "ctf1.toml"), "--wall-seconds", "60", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.t > 2, timeout=90)
            children = pids(rd)
            proc.kill()
            proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert set(children) == {"router", "world", "r1"}
    alive = wait_gone(children, 15)
    assert not alive, f"left running: {alive}"


def test_a_robot_past_its_restart_limit_is_given_up_and_the_others_go_on(tmp_path, endpoint):
    """restart_limit = 1: r1 killed once is restarted; killed again it is not, the supervisor
    reports the failure, and the world, after rejoin_timeout, says robot_gone and goes on with r2."""
    text = (CONFIGS / "ctf1.toml").read_text()
    block = 'controller = "scripted"\ntarget_base = "yellow"\n'
    second = '\n[[robots]]\nid = "r2"\nposition = [1.2, -2.0]\n' + block
    text = text.replace(block, block + "restart_limit = 1\n" + second, 1)
    cfg = tmp_path / "two.toml"
    cfg.write_text(text.replace('clock = "lockstep"', 'clock = "lockstep"\nrejoin_timeout = 2.0'))
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--wall-seconds", "25", "--run-dir", str(rd), "--listen", endpoint,
                    "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            statuses.wait(lambda k, st: st.t > 2, timeout=90)
            os.kill(pids(rd)["r1"], signal.SIGKILL)
            statuses.wait(lambda k, st: st.restarts == 1, timeout=90)  # the restarted process
            os.kill(pids(rd)["r1"], signal.SIGKILL)
        with watching_status(endpoint, "ctf1", "r2") as (node, statuses):
            _, last = statuses.wait(lambda k, st: True, timeout=60)  # r2 steps on without r1
            statuses.wait(lambda k, st: st.t > last.t + 5, timeout=60)
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, out + err
    assert "robot r1 exited with code -9" in out + err
    evs = [json.loads(line) for line in (rd / "events.jsonl").read_text().splitlines()]
    restarts = [e for e in evs if e["kind"] == "restart" and e["robot"] == "r1"]
    gone = [e for e in evs if e["kind"] == "robot_gone"]
    assert len(restarts) == 1 and [e["robot"] for e in gone] == ["r1"]
    assert max(e["tick"] for e in evs) > gone[0]["tick"]  # the world went on after giving up
    s = json.loads((rd / "summary.json").read_text())
    assert s["restarts"]["r1"] == 1 and s["restarts"]["r2"] == 0
