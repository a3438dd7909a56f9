"""Secure mode with real processes (issue 8): per-process credentials, authentication at the router
and a default-deny access-control list. A process holding robot r1's credentials cannot command
r2, read the truth or another robot's perception; a wrong password does not connect."""

from __future__ import annotations

import json
import stat
import threading
import time

import pytest

from swarm.bus.node import Node
from swarm.bus.session import SessionSpec
from swarm.errors import BusError
from swarm.protocol import Command, Perception, RobotStatus, Truth
from tests.integration.conftest import CONFIGS, Waiter, swarm_bg, wait_for_files

pytestmark = pytest.mark.integration


def _two_robots(tmp_path):
    text = (CONFIGS / "ctf1.toml").read_text()
    block = 'controller = "scripted"\ntarget_base = "yellow"\n'
    cfg = tmp_path / "two.toml"
    second = '\n[[robots]]\nid = "r2"\nposition = [1.2, -2.0]\n' + block
    cfg.write_text(text.replace(block, block + second, 1))
    return cfg


def _as(endpoint: str, conf, fleet: str = "ctf1", timeout: float = 20.0) -> Node:
    spec = SessionSpec(mode="client", connect=(endpoint,), connect_timeout=timeout, config_file=str(conf))
    return Node(spec, fleet)


def _wait_for(path, timeout=60.0):
    path.parent.mkdir(parents=True, exist_ok=True)
    wait_for_files(path.parent, path.exists, timeout, f"{path} to appear")


def test_only_the_right_robot_in(tmp_path, endpoint):
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(_two_robots(tmp_path)), "--secure", "--wall-seconds", "30", "--run-dir",
                    str(rd), "--listen", endpoint, "--quiet")
    secrets = rd / "secrets"
    seen = {"truth": 0, "r2_perception": 0, "monitor_truth": 0, "monitor_status": 0}
    lock = threading.Lock()

    def count(name):
        def on(_key, _msg):
            with lock:
                seen[name] += 1
        return on

    try:
        _wait_for(secrets / "monitor.json5")
        _wait_for(rd / "processes.json")
        monitor = _as(endpoint, secrets / "monitor.json5")
        monitor.subscribe(monitor.keys.truth(), Truth, count("monitor_truth"))
        monitor.subscribe(monitor.keys.all_status(), RobotStatus, count("monitor_status"))
        stepping = Waiter()
        monitor.subscribe(monitor.keys.all_status(), RobotStatus, stepping)
        stepping.wait(lambda k, st: True, timeout=60)  # the world is stepping: robots report
        thief = _as(endpoint, secrets / "robot-r1.json5")  # r1's credentials, not r1's process
        thief.subscribe(thief.keys.truth(), Truth, count("truth"))
        thief.subscribe(thief.keys.perception("r2"), Perception, count("r2_perception"))
        # a reader with the world's credentials sees what reaches the world's command subscription
        spy = _as(endpoint, secrets / "world.json5")
        arrived = {"r1": 0, "r2": 0}
        controls, last = threading.Event(), threading.Event()

        def on_cmd(key, cmd):
            if cmd.tick == 10**9:  # the marker: only the thief sends it
                with lock:
                    arrived[spy.keys.robot_of(key)] += 1
                    if arrived["r1"] >= 3:
                        controls.set()
            elif cmd.tick == 10**9 + 1:  # the thief's last message, on its own key
                last.set()

        spy.subscribe(spy.keys.all_cmds(), Command, on_cmd)
        forged = thief.publisher(thief.keys.cmd("r2"), lossless=True)
        own = thief.publisher(thief.keys.cmd("r1"), lossless=True)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:  # until the control (its own key) is seen to arrive
            forged.put(Command(tick=10**9, motor=(1.0, 1.0)))
            own.put(Command(tick=10**9))
            if controls.wait(0.1):
                break
        # one session's puts arrive in order: once this one is in, any forged one would be too
        forged.put(Command(tick=10**9, motor=(1.0, 1.0)))
        own.put(Command(tick=10**9 + 1))
        assert last.wait(20), "the thief's own last command never arrived"
        # knowledge: the monitor may ask a robot; a robot's credentials may not (not even its own)
        _wait_for(rd / "knowledge" / "r2.json")
        asked = monitor.query(monitor.keys.knowledge("r2"), timeout=5.0)
        assert [k for k, _ in asked] == [monitor.keys.knowledge("r2")]
        assert json.loads(asked[0][1])["robot"] == "r2"
        assert thief.query(thief.keys.knowledge("r2"), timeout=2.0) == []
        assert thief.query(thief.keys.knowledge("r1"), timeout=2.0) == []
        with pytest.raises(BusError, match="router unreachable"):
            wrong = json.loads((secrets / "robot-r1.json5").read_text())
            wrong["transport"]["auth"]["usrpwd"]["password"] = "not-the-password"
            (tmp_path / "wrong.json5").write_text(json.dumps(wrong))
            _as(endpoint, tmp_path / "wrong.json5", timeout=2.0)
        out, err = proc.communicate(timeout=120)
        thief.close()
        spy.close()
        monitor.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["deliveries"]["total"] >= 1 and s["late_commands"]["total"] == 0
    # what it sent on its own key arrived (and the world refused it as from the future); of what it
    # sent on r2's key nothing reached the world
    assert arrived["r1"] >= 3 and arrived["r2"] == 0
    assert s["dropped_messages"]["future_tick_cmds"] >= 1
    assert seen["truth"] == 0 and seen["r2_perception"] == 0
    assert seen["monitor_truth"] > 0 and seen["monitor_status"] > 0  # the allowed reader does get them
    assert stat.S_IMODE(secrets.stat().st_mode) == 0o700
    for f in secrets.iterdir():
        assert stat.S_IMODE(f.stat().st_mode) == 0o600, f


def test_tls_links_when_certificates_are_given(tmp_path, endpoint):
    import shutil
    import subprocess

    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed (needed to make test certificates)")

    def ssl(*args):
        subprocess.run(["openssl", *args], check=True, capture_output=True, cwd=tmp_path, timeout=60)

    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=swarm-test-ca")
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "key.pem", "-out", "srv.csr",
        "-subj", "/CN=localhost")
    (tmp_path / "ext.cnf").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    ssl("x509", "-req", "-in", "srv.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
        "cert.pem", "-days", "2", "-extfile", "ext.cnf")
    cfg = tmp_path / "tls.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text() + "\n[bus.security]\nenabled = true\n"
                   f'tls_certificate = "{tmp_path / "cert.pem"}"\n'
                   f'tls_private_key = "{tmp_path / "key.pem"}"\n'
                   f'tls_root_ca = "{tmp_path / "ca.pem"}"\n')
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(cfg), "--sim-seconds", "40", "--run-dir", str(rd), "--listen", endpoint,
                    "--quiet")
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, out + err
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["deliveries"]["total"] >= 1
    assert s["router"].startswith("tls/") and "listening on tls/" in (rd / "logs" / "router.log").read_text()


def test_nobody_forges_the_worlds_events_the_supervisors_or_another_robots_status(tmp_path, endpoint):
    """r1's credentials and a monitor's try to publish an `end` event as the world, a restart as
    the supervisor and r2's status: none of it reaches a reader, while r1's own status does."""
    from swarm.protocol import WorldEvent

    rd = tmp_path / "run"
    proc = swarm_bg("up", str(_two_robots(tmp_path)), "--secure", "--wall-seconds", "20", "--run-dir",
                    str(rd), "--listen", endpoint, "--quiet")
    secrets = rd / "secrets"
    got: dict[str, int] = {"world_end": 0, "supervisor": 0, "r2_status": 0, "r1_status": 0, "world": 0}
    lock = threading.Lock()
    own_arrived = threading.Event()
    marker = 10**9
    try:
        _wait_for(secrets / "supervisor.json5")
        _wait_for(rd / "processes.json")
        spy = _as(endpoint, secrets / "supervisor.json5")  # reads what the supervisor reads

        def on_event(key, ev):
            if key == spy.keys.events():
                with lock:
                    got["world"] += 1  # the real ones: the spy does read the world's events
            if ev.tick == marker:
                with lock:
                    got["supervisor" if key == spy.keys.supervisor_events() else "world_end"] += 1

        def on_status(key, st):
            if st.tick == marker:
                with lock:
                    got[f"{spy.keys.robot_of(key)}_status"] += 1
                if spy.keys.robot_of(key) == "r1":
                    own_arrived.set()

        spy.subscribe(spy.keys.events(), WorldEvent, on_event)
        spy.subscribe(spy.keys.supervisor_events(), WorldEvent, on_event)
        spy.subscribe(spy.keys.all_status(), RobotStatus, on_status)
        stepping = Waiter()
        spy.subscribe(spy.keys.all_status(), RobotStatus, stepping)
        stepping.wait(lambda k, st: True, timeout=60)
        thief = _as(endpoint, secrets / "robot-r1.json5")
        monitor = _as(endpoint, secrets / "monitor.json5")
        end = WorldEvent("end", marker, 1e6, detail={"ticks": float(marker)})
        restart = WorldEvent("restart", marker, 1e6, robot="r2", detail={"exit_code": 1.0})
        forged = [(thief, thief.keys.events(), end), (thief, thief.keys.supervisor_events(), restart),
                  (monitor, monitor.keys.events(), end), (monitor, monitor.keys.supervisor_events(), restart),
                  (thief, thief.keys.status("r2"),
                   RobotStatus("r2", marker, 1e6, "scripted", "forged", 0, 0.0))]
        pubs = [(node.publisher(key, lossless=True), msg) for node, key, msg in forged]
        own = thief.publisher(thief.keys.status("r1"), lossless=True)
        mine = RobotStatus("r1", marker, 1e6, "scripted", "own", 0, 0.0)
        for _ in range(200):  # until the control, on its own key, is seen to arrive
            for pub, msg in pubs:
                pub.put(msg)
            own.put(mine)
            if own_arrived.wait(0.1):
                break
        for pub, msg in pubs:  # one session's puts arrive in order: after these, the control
            pub.put(msg)
        own_arrived.clear()
        own.put(mine)
        assert own_arrived.wait(20), "the thief's own status never arrived"
        out, err = proc.communicate(timeout=120)
        for node in (thief, monitor, spy):
            node.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out + err
    assert got["r1_status"] >= 2 and got["world"] > got["world_end"]
    assert got["world_end"] == got["supervisor"] == got["r2_status"] == 0
    s = json.loads((rd / "summary.json").read_text())
    assert s["completed"] and s["restarts"] == {"r1": 0, "r2": 0}
    evs = [json.loads(line) for line in (rd / "events.jsonl").read_text().splitlines()]
    assert not any(e["tick"] == marker for e in evs)
