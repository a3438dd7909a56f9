"""`swarm experiment run --executor dask` on a real cluster: a `dask scheduler` and two
`dask worker`s on loopback, each worker in a working and temporary directory of its own (they
share nothing with the client). A tiny experiment (2 conditions x 2 seeds) gives the report the
local executor writes, number for number (wall times aside), although one worker is killed in
the middle of a run; resume submits nothing again."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from tests.integration.conftest import CONFIGS, ENV, swarm, wait_for_files

pytestmark = pytest.mark.integration

DASK = str(Path(sys.executable).with_name("dask"))
WALL = {"wall_seconds", "rtf", "wall"}


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(argv: list[str], cwd: Path, log: Path, env: dict | None = None) -> subprocess.Popen:
    cwd.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen(argv, cwd=cwd, env=env or ENV, stdout=open(log, "w"),  # noqa: SIM115
                            stderr=subprocess.STDOUT, start_new_session=True)


def _wait_for_workers(port: int, n: int) -> None:
    """Block until the scheduler listens and n workers have joined it (distributed's own
    connect-with-retry and `wait_for_workers`: no polling here)."""
    from distributed import Client

    with Client(f"tcp://127.0.0.1:{port}", timeout="60s") as c:
        c.wait_for_workers(n, timeout=120)


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)


def _rows(path: Path) -> list[dict]:
    with open(path) as f:
        return [{k: v for k, v in r.items() if k not in WALL} for r in csv.DictReader(f)]


def _summary(path: Path) -> dict:
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items() if k not in WALL and "wall" not in k}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x
    return clean(json.loads(path.read_text()))


def test_a_dask_cluster_runs_the_experiment_as_the_local_executor_does(tmp_path):
    exp = tmp_path / "tiny.toml"
    exp.write_text(f"""
[experiment]
name = "tiny"
scenario = "{CONFIGS / 'ctf3.toml'}"
seeds = 2
sim_seconds = 60.0
compare = ["best", "nearest"]
metrics = ["time", "reward_rate", "base_share"]
plots = []
[conditions.nearest]
"robots.*.target_base" = "nearest"
[conditions.best]
"robots.*.target_base" = "best"
""")
    local = tmp_path / "local"
    r = swarm("experiment", "run", str(exp), "--out", str(local), "--jobs", "2", timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr

    port = _port()
    sched = _start([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                    "--no-dashboard"], tmp_path / "scheduler", tmp_path / "scheduler.log")
    workers = []
    try:
        for name in ("a", "b"):
            home = tmp_path / f"worker-{name}"
            (home / "tmp").mkdir(parents=True)
            workers.append(_start([DASK, "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1",
                                   "--nworkers", "1", "--no-dashboard", "--name", name],
                                  home, tmp_path / f"worker-{name}.log",
                                  {**ENV, "TMPDIR": str(home / "tmp")}))
        assert sched.poll() is None
        _wait_for_workers(port, 2)
        out = tmp_path / "dask"
        client = subprocess.Popen(
            [sys.executable, "-m", "swarm", "experiment", "run", str(exp), "--out", str(out),
             "--executor", "dask", "--scheduler", f"tcp://127.0.0.1:{port}"],
            env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # kill worker a while it holds a run: woken by the worker's files (the run happens
        # inside a worker process, there is no message of its start to wait on)
        scratch = tmp_path / "worker-a" / "tmp"
        wait_for_files(scratch, lambda: any(scratch.glob("swarm-dask-run-*/run/events.jsonl")),
                       120, "worker a running something", client)
        _kill(workers[0])
        stdout, stderr = client.communicate(timeout=600)
        assert client.returncode == 0, stdout + stderr
        assert "4 runs made now" in stdout, stdout
        for cond in ("nearest", "best"):
            for seed in (1, 2):
                rd = out / "runs" / cond / f"seed-{seed}"
                assert json.loads((rd / "summary.json").read_text())["completed"]
                assert not list(rd.parent.glob(f"seed-{seed}.failed-*"))
        assert _rows(out / "runs.csv") == _rows(local / "runs.csv")
        assert (out / "episodes.csv").read_text() == (local / "episodes.csv").read_text()
        assert _summary(out / "summary.json") == _summary(local / "summary.json")
        # resume: nothing is submitted again
        r = swarm("experiment", "run", str(exp), "--out", str(out), "--executor", "dask",
                  "--scheduler", f"tcp://127.0.0.1:{port}", timeout=120)
        assert r.returncode == 0 and "0 runs made now, 4 finished earlier" in r.stdout, r.stdout
    finally:
        for w in workers:
            _kill(w)
        _kill(sched)


def test_dask_options_need_the_dask_executor(tmp_path):
    r = swarm("experiment", "run", str(CONFIGS / "experiments" / "ctf3-nearest-vs-best.toml"),
              "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--scheduler and --shared-dir need --executor dask" in r.stderr


def test_a_local_dask_cluster_with_a_shared_directory_writes_the_runs_in_place(tmp_path):
    """Without --scheduler: a LocalCluster of --jobs workers; with --shared-dir the workers
    write each run into --out themselves (nothing is packed back)."""
    exp = tmp_path / "small.toml"
    exp.write_text(f"""
[experiment]
name = "small"
scenario = "{CONFIGS / 'ctf1.toml'}"
seeds = 2
sim_seconds = 30.0
metrics = ["time"]
plots = []
[conditions.only]
""")
    out = tmp_path / "out"
    r = swarm("experiment", "run", str(exp), "--out", str(out), "--executor", "dask", "--jobs", "2",
              "--shared-dir", timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 runs made now" in r.stdout
    for seed in (1, 2):
        rd = out / "runs" / "only" / f"seed-{seed}"
        assert json.loads((rd / "summary.json").read_text())["completed"]
        assert (rd / "up.log").exists()
    assert not list((out / "runs" / "only").glob(".seed-*-scenario.toml"))
