"""`make docker-test` (not part of `make test`): the compose fleet, built and run with a real
Docker engine (../shared/tools/docker-engine.sh sets one up on a machine without Docker Hub).

- `docker compose -f docker/compose.yaml up --build`: the containerised ctf1 robot delivers;
- the router, stopped, is restarted by compose and the fleet delivers again;
- the world, killed, is restarted by compose and goes on from its snapshot (not from tick 0);
- the run directory belongs to the user who started it (not root), and `down` stops every
  container cleanly.
Its observer is a `swarm` client on the host, on the published router port (127.0.0.1).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMPOSE = ROOT / "docker" / "compose.yaml"
pytestmark = pytest.mark.skipif(shutil.which("docker") is None, reason="no docker engine here")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def fleet():
    port, name = _free_port(), f"test-{int(time.time())}"
    env = {**os.environ, "SWARM_PORT": str(port), "RUN_NAME": name,
           "SWARM_UID": str(os.getuid()), "SWARM_GID": str(os.getgid())}
    (ROOT / "runs" / "compose").mkdir(parents=True, exist_ok=True)
    project = ["docker", "compose", "-f", str(COMPOSE), "-p", "swarmtest"]

    def compose(*args, check=True, timeout=900):
        return subprocess.run([*project, *args], env=env, cwd=ROOT, capture_output=True, text=True,
                              timeout=timeout, check=check)

    compose("up", "--build", "-d")
    try:
        yield {"port": port, "run": ROOT / "runs" / "compose" / name, "compose": compose}
    finally:
        compose("logs", "--no-color", check=False)
        compose("down", "--timeout", "30", check=False)


class Deliveries:
    """The world's events seen through the published router port."""

    def __init__(self, port: int):
        from swarm.bus.node import Node
        from swarm.bus.session import SessionSpec
        from swarm.protocol import WorldEvent

        self.node = Node(SessionSpec(mode="client", connect=(f"tcp/127.0.0.1:{port}",),
                                     connect_timeout=60.0), "ctf1")
        self.times: list[float] = []
        self._cond = threading.Condition()

        def on_event(_key, ev: WorldEvent) -> None:
            if ev.kind == "delivered":
                with self._cond:
                    self.times.append(ev.t)
                    self._cond.notify_all()

        self.node.subscribe(self.node.keys.events(), WorldEvent, on_event)

    def wait_more(self, than: int, timeout: float) -> list[float]:
        with self._cond:
            assert self._cond.wait_for(lambda: len(self.times) > than, timeout), \
                f"no delivery after {than} within {timeout} s"
            return list(self.times)


def _container(fleet, service: str) -> dict:
    out = fleet["compose"]("ps", "--all", "--format", "json", service).stdout.strip()
    rows = [json.loads(line) for line in out.splitlines()] if not out.startswith("[") else json.loads(out)
    return rows[0]


def _restarts(fleet, service: str) -> int:
    cid = _container(fleet, service)["ID"]
    return int(subprocess.run(["docker", "inspect", "-f", "{{.RestartCount}}", cid],
                              capture_output=True, text=True, check=True).stdout)


@pytest.mark.timeout(1800)
def test_the_containerised_fleet_delivers_survives_restarts_and_stops_cleanly(fleet):
    seen = Deliveries(fleet["port"])
    try:
        seen.wait_more(0, timeout=300)
        # the router: stopped from inside (SIGTERM to its process) -> compose starts it again
        fleet["compose"]("exec", "-T", "router", "python", "-c",
                         "import os, signal; os.kill(1, signal.SIGTERM)", check=False)
        deadline = time.monotonic() + 60
        while _restarts(fleet, "router") < 1 and time.monotonic() < deadline:
            time.sleep(1)
        assert _restarts(fleet, "router") >= 1
        n = len(seen.times)
        seen.wait_more(n, timeout=300)  # world and robot came back to the new router
        # the world: killed from the host (not a manual stop) -> restarted, from its snapshot
        snapshot = fleet["run"] / "world_state.json"
        assert snapshot.exists()
        pid = subprocess.run(["docker", "inspect", "-f", "{{.State.Pid}}",
                              _container(fleet, "world")["ID"]], capture_output=True, text=True,
                             check=True).stdout.strip()
        subprocess.run(["kill", "-9", pid], check=True)
        deadline = time.monotonic() + 120
        while _restarts(fleet, "world") < 1 and time.monotonic() < deadline:
            time.sleep(1)
        assert _restarts(fleet, "world") >= 1
        before = max(seen.times)
        times = seen.wait_more(len(seen.times), timeout=300)
        assert max(times) > before  # the clock went on: resumed, not from tick 0
        logs = fleet["compose"]("logs", "--no-color", "world").stdout
        assert "resumed from its snapshot" in logs
    finally:
        seen.node.close()
    # files of the run belong to the user who started it
    owners = {p.stat().st_uid for p in fleet["run"].rglob("*")}
    assert owners == {os.getuid()}
    down = fleet["compose"]("down", "--timeout", "30")
    assert down.returncode == 0
    left = fleet["compose"]("ps", "--all", "-q").stdout.strip()
    assert left == ""
