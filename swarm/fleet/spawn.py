"""Child processes of the supervisor: started in their own session, dying with their parent.

Each child runs `python -m swarm ROLE ...` with one BLAS/OpenMP thread (2 cores shared by many
processes), its output appended to a log file. On Linux the child asks the kernel to send it
SIGTERM when the supervisor dies (PR_SET_PDEATHSIG), so even a SIGKILLed supervisor leaves no
orphan behind.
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

THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMEXPR_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:  # not Linux: the supervisor's own cleanup has to do
        pass


@dataclass
class Child:
    """A supervised process and the command that (re)starts it."""

    name: str
    argv: list[str]
    log_path: Path
    proc: subprocess.Popen | None = None
    restarts: int = 0
    started: float = 0.0
    exit_codes: list[int] = field(default_factory=list)

    def start(self) -> None:
        env = {**os.environ, **THREAD_ENV}
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.log_path, "ab") as out:
            self.proc = subprocess.Popen(
                self.argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=env, start_new_session=True, preexec_fn=_die_with_parent)
        self.started = time.monotonic()

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def stop(self, timeout: float = 5.0, grace: float = 0.0) -> int | None:
        """Wait `grace` s for it to exit by itself, then SIGTERM, then SIGKILL after `timeout`."""
        if self.proc is None:
            return None
        if grace > 0:
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                pass
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def swarm_argv(*args: str) -> list[str]:
    """argv that runs the `swarm` CLI with this interpreter."""
    return [sys.executable, "-m", "swarm", *args]
