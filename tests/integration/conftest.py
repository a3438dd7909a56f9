"""Helpers for tests that start real fleets: `swarm up` as a subprocess, a client on its router."""

from __future__ import annotations

import contextlib
import json
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from swarm.bus.session import free_tcp_endpoint

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def swarm(*args: str, **kw) -> subprocess.CompletedProcess:
    """Run the CLI to completion."""
    return subprocess.run([sys.executable, "-m", "swarm", *args], capture_output=True, text=True,
                          env=ENV, cwd=ROOT, timeout=kw.pop("timeout", 240), **kw)


def swarm_bg(*args: str) -> subprocess.Popen:
    """Start the CLI in the background."""
    return subprocess.Popen([sys.executable, "-m", "swarm", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)


def events(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "events.jsonl").read_text().splitlines()]


def without_wall(evs: list[dict]) -> list[dict]:
    return [{k: v for k, v in e.items() if k != "wall"} for e in evs]


def summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


@pytest.fixture
def endpoint() -> str:
    return free_tcp_endpoint()


class Waiter:
    """Collects messages from a zenoh handler thread; wait(pred) blocks until one matches."""

    def __init__(self) -> None:
        self.items: list = []
        self._cond = threading.Condition()

    def __call__(self, *item) -> None:
        with self._cond:
            self.items.append(item)
            self._cond.notify_all()

    def wait(self, pred, timeout: float = 60.0):
        with self._cond:
            ok = self._cond.wait_for(lambda: any(pred(*i) for i in self.items), timeout)
        assert ok, f"nothing matched within {timeout} s; got {self.items[-5:]}"
        return next(i for i in self.items if pred(*i))


@contextlib.contextmanager
def watching_status(endpoint: str, fleet: str, robot: str | None = "r1"):
    """A client on a fleet's router (waiting for it to come up) with a Waiter of robot status:
    of one robot, or of every robot with `robot=None`."""
    from swarm.bus.node import Node
    from swarm.bus.session import SessionSpec
    from swarm.protocol import RobotStatus

    statuses = Waiter()
    spec = SessionSpec(mode="client", connect=(endpoint,), connect_timeout=60)
    with Node(spec, fleet) as node:
        key = node.keys.status(robot) if robot else node.keys.all_status()
        node.subscribe(key, RobotStatus, statuses)
        yield node, statuses


def pids(run_dir: Path) -> dict[str, int]:
    """Process name → pid of a running fleet, from its processes.json."""
    return {k: v["pid"] for k, v in json.loads((run_dir / "processes.json").read_text()).items()}


def wait_gone(procs: dict[str, int], timeout: float) -> dict[str, int]:
    """Wait for each process to exit, as an event (a pidfd is readable once it has exited); the
    ones still running after `timeout` s are SIGKILLed and returned."""
    alive = {}
    deadline = time.monotonic() + timeout
    for name, pid in procs.items():
        try:
            fd = os.pidfd_open(pid)
        except ProcessLookupError:
            continue
        try:
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                alive[name] = pid
        finally:
            os.close(fd)
    for pid in alive.values():
        os.kill(pid, signal.SIGKILL)
    return alive


def wait_for_files(root: Path, ready, timeout: float, what: str,
                   proc: subprocess.Popen | None = None) -> None:
    """Block until `ready()` holds, woken by the file system (inotify, recursive under `root`)
    whenever something under `root` is created or written, or when `proc` exits (then its output
    is shown); AssertionError naming `what` after `timeout` s."""
    from watchdog.events import FileSystemEventHandler
    from watchdog.observers import Observer

    changed = threading.Event()

    class Wake(FileSystemEventHandler):
        def on_any_event(self, event) -> None:
            changed.set()

    observer = Observer()
    observer.schedule(Wake(), str(root), recursive=True)
    observer.start()
    if proc is not None:
        threading.Thread(target=lambda: (proc.wait(), changed.set()), daemon=True).start()
    deadline = time.monotonic() + timeout
    try:
        while not ready():
            if proc is not None and proc.poll() is not None:
                raise AssertionError(f"{what}: the process ended first: {proc.communicate()}")
            left = deadline - time.monotonic()
            assert left > 0, f"{what} within {timeout:g} s"
            changed.wait(left)
            changed.clear()
    finally:
        observer.stop()
        observer.join()


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def browser():
    assert CHROMIUM, "chromium is not installed (make test installs it with apt-get)"
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()
