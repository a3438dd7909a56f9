"""Child processes of the supervisor: started in their own session, dying with their parent.

Each child runs `python -m swarm ROLE ...` with one BLAS/OpenMP thread (2 cores shared by many
processes), its output appended to a log file. The child itself asks the kernel, first thing,
to send it SIGTERM when the supervisor dies (`die_with_parent`, PR_SET_PDEATHSIG), and exits
if the supervisor is already gone, so even a SIGKILLed supervisor leaves no orphan behind.
(This is done in the child rather than in a `preexec_fn`, which is unsafe in a process that
runs threads, as the supervisor's Zenoh session does.)
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from swarm.fleet.zygote import Forked, Zygote

THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMEXPR_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
PARENT_ENV = "SWARM_SUPERVISOR_PID"
"""Environment variable naming the supervisor's pid in its children."""


def die_with_parent() -> None:
    """In a supervised child: get SIGTERM when the supervisor dies; exit if it already has."""
    parent = os.environ.get(PARENT_ENV)
    if not parent:
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the supervisor's own cleanup has to do
        return
    if os.getppid() != int(parent):  # the supervisor died before prctl took effect
        sys.exit(143)


@dataclass
class Child:
    """A supervised process and the command that (re)starts it."""

    name: str
    argv: list[str]
    log_path: Path
    proc: subprocess.Popen | Forked | None = None
    restarts: int = 0
    started: float = 0.0
    exit_codes: list[int] = field(default_factory=list)
    terminated: bool = False
    """SIGTERM was sent to its current process (by `terminate` or `stop`): it is meant to end."""
    env: dict[str, str] = field(default_factory=lambda: dict(THREAD_ENV))
    """What it has in its environment besides the supervisor's (and `PARENT_ENV`)."""
    zygote: Zygote | None = None
    """The fork server that starts it (swarm/fleet/zygote.py), if any; else it is spawned."""

    def start(self) -> None:
        env = {**os.environ, **self.env, PARENT_ENV: str(os.getpid())}
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        if self.zygote is not None and self.zygote.usable(self.argv):
            self.proc = self.zygote.fork(self.argv, env, self.log_path)
            if self.proc is not None:
                self.started = time.monotonic()
                self.terminated = False
                return
        with open(self.log_path, "ab") as out:
            self.proc = subprocess.Popen(
                self.argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=env, start_new_session=True)
        self.started = time.monotonic()
        self.terminated = False

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def terminate(self) -> None:
        """Send SIGTERM once (a second one could land in the child's interpreter teardown)."""
        if self.proc is not None and self.proc.poll() is None and not self.terminated:
            self.proc.terminate()
            self.terminated = True

    def kill(self) -> int | None:
        """SIGKILL (a hung process does not answer SIGTERM) and reap it; its exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.kill()
        return self.proc.wait()

    def stop(self, timeout: float = 5.0, grace: float = 0.0) -> int | None:
        """Wait `grace` s for it to exit by itself, SIGTERM (once), SIGKILL after `timeout`."""
        if self.proc is None:
            return None
        if grace > 0:
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                pass
        if self.proc.poll() is None:
            self.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def swarm_argv(*args: str) -> list[str]:
    """argv that runs the `swarm` CLI with this interpreter."""
    return [sys.executable, "-m", "swarm", *args]
