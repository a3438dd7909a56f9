"""A fork server for robot processes (issue 21): the scientific stack imported once, not per robot.

A learning robot spends most of its start-up importing numpy, scipy and scikit-learn (about 2 s
of CPU each, measured; 20 robots on 2 cores wait about 20 s for their imports alone). `swarm up`
therefore starts one *zygote* (`python -m swarm.fleet.zygote`) that imports what a robot needs
and then forks a robot for each request of the supervisor. The forked robots share the imported
pages copy-on-write.

How a forked robot stays a child of the supervisor, as a spawned one is:
- The supervisor marks itself a child subreaper (`PR_SET_CHILD_SUBREAPER`). The zygote forks an
  intermediate process, which starts a new session, forks the robot and exits; the kernel then
  hands the orphaned robot to its nearest subreaper, the supervisor, which reaps it with
  `waitpid` (`Forked`, the `subprocess.Popen` subset `Child` uses).
- The robot waits until it is the supervisor's child before it runs `swarm robot ...`, so that
  `die_with_parent` (PR_SET_PDEATHSIG) is armed against the supervisor, not the intermediate.
- Its environment, working directory, standard streams (the log file, appended) and argv are the
  request's, exactly what `subprocess.Popen` would have given it.

The zygote is single-threaded when it forks (it imports no bus session; Zenoh starts its threads
only when a session opens, in the robot). It answers one request at a time over a socket pair and
exits when the supervisor closes its end (or dies: it is a supervised child too). Where it cannot
be used (not Linux, no subreaper, the zygote gone, an argv that is not `swarm robot ...`) the
supervisor spawns as before (`swarm up --spawn-robots` always does).
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import gc
import importlib
import json
import logging
import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from swarm.fleet.spawn import PARENT_ENV

log = logging.getLogger(__name__)

PRELOAD = ("swarm.cli", "swarm.cli.process", "swarm.bus.node", "swarm.robot.process",
           "swarm.robot.learning", "swarm.robot.learned", "swarm.robot.scripted",
           "swarm.skill.models", "swarm.skill.layer", "swarm.imitation.imitator",
           "swarm.imitation.recognize", "swarm.strategy")
"""What a robot process imports (any controller), imported once in the zygote."""

REPARENT_TIMEOUT = 5.0
"""Wall seconds a forked robot waits to become the supervisor's child."""

PR_SET_CHILD_SUBREAPER = 36


def become_subreaper() -> bool:
    """Make this process the reaper of its orphaned descendants (Linux); False if it cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


class Forked:
    """A process the zygote forked for us, reparented to this process: what `Child` uses of
    `subprocess.Popen` (pid, poll, wait, terminate, kill, returncode)."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere: it is gone, how is unknown
                self.returncode = -1
                return self.returncode
            if pid == self.pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """Its exit code (negative: the signal), waiting at most `timeout` s (TimeoutExpired)."""
        if self.poll() is not None:
            return self.returncode
        try:
            fd = os.pidfd_open(self.pid)
        except (OSError, AttributeError):
            fd = None
        try:
            if fd is not None:
                if not select.select([fd], [], [], timeout)[0]:
                    raise subprocess.TimeoutExpired(str(self.pid), timeout)
            else:  # no pidfd: a blocking wait, or short naps until the deadline
                deadline = None if timeout is None else time.monotonic() + timeout
                while self.poll() is None:
                    if deadline is not None and time.monotonic() >= deadline:
                        raise subprocess.TimeoutExpired(str(self.pid), timeout)
                    time.sleep(0.01)
        finally:
            if fd is not None:
                os.close(fd)
        if self.poll() is None:  # the pidfd said it ended: reap it
            _, status = os.waitpid(self.pid, 0)
            self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, sig)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


class Zygote:
    """The supervisor's side: starts the fork server and asks it for robots."""

    def __init__(self, log_path: Path, env: dict[str, str]) -> None:
        self.log_path = log_path
        self._sock, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(log_path, "ab") as out:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "swarm.fleet.zygote", "--fd", str(theirs.fileno())],
                stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env={**os.environ, **env, PARENT_ENV: str(os.getpid())},  # dies with us
                pass_fds=(theirs.fileno(),), start_new_session=True)
        theirs.close()
        self._reader = self._sock.makefile("r", encoding="utf-8")

    @staticmethod
    def usable(argv: list[str]) -> bool:
        """Whether `argv` is a robot the zygote can fork (`python -m swarm robot ...`)."""
        return argv[:4] == [sys.executable, "-m", "swarm", "robot"]

    def fork(self, argv: list[str], env: dict[str, str], log_path: Path) -> Forked | None:
        """A robot running `argv` with environment `env` (complete), its output appended to
        `log_path`; None if the zygote cannot (it is gone): then spawn it."""
        if self.proc.poll() is not None:
            return None
        request = {"args": argv[3:], "env": env, "log": str(log_path), "cwd": os.getcwd(),
                   "parent": os.getpid()}
        try:
            self._sock.sendall((json.dumps(request) + "\n").encode())
            reply = json.loads(self._reader.readline() or "{}")
        except (OSError, ValueError) as e:
            log.warning("fork server: %s; spawning instead", e)
            return None
        if "pid" not in reply:
            log.warning("fork server: %s; spawning instead", reply.get("error", "no answer"))
            return None
        return Forked(int(reply["pid"]))

    def close(self) -> None:
        """Stop the zygote (it exits when its socket closes)."""
        with contextlib.suppress(OSError):
            self._reader.close()
            self._sock.close()
        try:
            self.proc.wait(5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


# -- the zygote process ------------------------------------------------------------------------
def _robot(request: dict, sock: socket.socket) -> None:
    """In the forked robot: become the request's process, run `swarm ARGS`, exit."""
    code = 1
    try:
        os.close(sock.fileno())  # the zygote's socket (its Python object lives on, unused)
        deadline = time.monotonic() + REPARENT_TIMEOUT
        while os.getppid() != request["parent"]:  # the intermediate exits at once
            if time.monotonic() > deadline:
                os._exit(70)
            time.sleep(0.0005)
        os.setsid()  # a session of its own, as `Popen(start_new_session=True)` gives
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGCHLD):
            signal.signal(sig, signal.SIG_DFL)
        fd = os.open(request["log"], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
        os.close(null)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        sys.argv = ["swarm", *request["args"]]
        from swarm.cli import main

        try:
            main()
            code = 0
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException:  # noqa: BLE001 - a forked child must never return into the zygote
        import traceback

        traceback.print_exc()
    finally:
        with contextlib.suppress(Exception):
            logging.shutdown()
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


def _fork(request: dict, sock: socket.socket) -> int:
    """Fork the intermediate, which forks the robot and exits; the robot's pid."""
    r, w = os.pipe()
    mid = os.fork()
    if mid == 0:
        try:
            os.close(r)
            pid = os.fork()
            if pid == 0:
                os.close(w)
                _robot(request, sock)
            os.write(w, str(pid).encode())
        finally:
            os._exit(0)
    os.close(w)
    with os.fdopen(r, "rb") as pipe:
        raw = pipe.read()
    os.waitpid(mid, 0)
    if not raw:
        raise OSError("the intermediate process could not fork")
    return int(raw)


def load(preload: tuple[str, ...]) -> None:
    """Import `preload`, then move every object to the permanent generation (`gc.freeze`): the
    forked robots share these pages copy-on-write, and a child's first full collection walked
    every inherited object and so copied the whole heap. Measured with `swarm bench soak
    --robots 20` (realtime, 40 s): every robot answered one perception 200-665 ms late, one after
    the other 13-16 s into the run (ticks 129-162), p99 25.9 ms; frozen, the largest latency is
    35 ms (the first tick), p99 18.5 ms."""
    for name in preload:
        importlib.import_module(name)
    gc.collect()
    gc.freeze()


def serve(fd: int, preload: tuple[str, ...] = PRELOAD) -> None:
    """Import `preload`, then fork a robot for each request on socket `fd` until it closes."""
    from swarm.fleet.spawn import die_with_parent

    die_with_parent()  # and it exits when the supervisor's end of the socket closes
    t0 = time.monotonic()
    load(preload)
    print(f"fork server ready: {len(sys.modules)} modules imported in "
          f"{time.monotonic() - t0:.1f} s", flush=True)
    sock = socket.socket(fileno=fd)
    reader = sock.makefile("r", encoding="utf-8")
    for line in reader:
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            request = json.loads(line)
            reply = {"pid": _fork(request, sock)}
            print(f"forked pid {reply['pid']}: swarm {' '.join(request['args'])}", flush=True)
        except (OSError, ValueError, KeyError) as e:
            reply = {"error": f"{type(e).__name__}: {e}"}
        sock.sendall((json.dumps(reply) + "\n").encode())


def main() -> None:
    p = argparse.ArgumentParser(description="Fork server for robot processes (swarm up).")
    p.add_argument("--fd", type=int, required=True)
    serve(p.parse_args().fd)


if __name__ == "__main__":
    main()
