"""`swarm experiment run --executor dask`: every (condition, seed) as a task on a Dask cluster.

The client (`swarm experiment run`) prepares the output directory as the local executor does
(runner.prepare) and submits each run that is not finished yet as one task to a Dask
distributed scheduler — the one at `--scheduler tcp://HOST:8786`, or, without it, a
`LocalCluster` with one single-threaded worker process per core. A task carries everything the
run needs as data (the condition's scenario as TOML text, the seed, the stop rule, the engine),
so a worker needs no file of the client's: it runs `swarm up` (runner.run_one) in a scratch
directory of its own, packs the finished run directory (tar.gz, in memory) and hands it back; the
client unpacks it where the local executor would have written it. With `--shared-dir` the
workers see the client's output directory at the same path and write the run there directly.

Everything else is the local executor's: finished runs are not resubmitted (resume), a failed
run comes back with its logs and a `failed.json`, the next `run` retries it, the progress bar
advances as runs finish. A run is a pure function of (scenario, seed, engine), so where it ran
does not change it: the report equals the local one number for number (wall times aside).
A worker that dies mid-run loses its task to the scheduler, which gives it to another worker
(Dask's `distributed.scheduler.allowed-failures`, 3 by default); a run that a worker had half
written is started afresh there. Task keys name the run (`swarm-run-<condition>-<seed>-<n>`), so
the dashboard shows what runs where.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tarfile
import tempfile
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path

from swarm.experiment import runner
from swarm.experiment.runner import RunResult, RunSpec, is_finished
from swarm.experiment.spec import Experiment
from swarm.rundir import RunDir


def _pack(run_dir: Path) -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        tar.add(run_dir, arcname=".")
    return buf.getvalue()


def _unpack(data: bytes, run_dir: Path) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        tar.extractall(run_dir, filter="data")


def remote_run(exp: Experiment, condition: str, seed: int, scenario_toml: str,
               engine: str | None, shared_run_dir: str | None) -> dict:
    """On a worker: make the run, return its status, wall time and (unless shared) its files."""
    if shared_run_dir is not None:
        rd = Path(shared_run_dir)
        scen = rd.parent / f".{rd.name}-scenario.toml"
        rd.parent.mkdir(parents=True, exist_ok=True)
        scen.write_text(scenario_toml)
        res = runner.run_one(exp, RunSpec(condition, seed, rd, scen), engine)
        scen.unlink(missing_ok=True)
        return {"status": res.status, "wall": res.wall, "archive": None,
                "worker_pid": os.getpid()}
    with tempfile.TemporaryDirectory(prefix="swarm-dask-run-") as tmp:
        scen = Path(tmp) / "scenario.toml"
        scen.write_text(scenario_toml)
        rd = Path(tmp) / "run"
        res = runner.run_one(exp, RunSpec(condition, seed, rd, scen), engine)
        return {"status": res.status, "wall": res.wall, "archive": _pack(rd),
                "worker_pid": os.getpid()}


def _client(scheduler: str | None, jobs: int):
    """A client of the scheduler at `scheduler`, or of a LocalCluster of `jobs` workers."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster), cluster


def run_experiment(exp: Experiment, out: Path, jobs: int,
                   on_result: Callable[[RunResult], None] | None = None,
                   conditions: Sequence[str] | None = None, engine: str | None = None,
                   scheduler: str | None = None, shared_dir: bool = False,
                   mixed_code: bool = False) -> list[RunResult]:
    """As runner.run_experiment, with the runs on a Dask cluster; results in plan order."""
    from distributed import as_completed

    specs, results, todo = runner.plan(exp, out, conditions, on_result, mixed_code)
    if not todo:
        return [results[rs] for rs in specs]
    client, cluster = _client(scheduler, jobs)
    tag = uuid.uuid4().hex[:8]
    try:
        futures = {}
        for rs in todo:
            runner.set_aside(rs.run_dir)
            shared = str(rs.run_dir.resolve()) if shared_dir else None
            fut = client.submit(remote_run, exp, rs.condition, rs.seed, rs.scenario_file.read_text(),
                                engine, shared, key=f"swarm-run-{rs.condition}-{rs.seed}-{tag}",
                                pure=False)
            futures[fut] = rs
        for fut in as_completed(list(futures)):
            rs = futures[fut]
            try:
                got = fut.result()
            except Exception as e:  # noqa: BLE001 (the task itself failed: record, go on)
                rs.run_dir.mkdir(parents=True, exist_ok=True)
                runner.record_failure(rs, -1, f"the dask task failed: {type(e).__name__}: {e}")
                results[rs] = RunResult(rs, "failed")
            else:
                if got["archive"] is not None:
                    if rs.run_dir.exists():
                        shutil.rmtree(rs.run_dir)
                    _unpack(got["archive"], rs.run_dir)
                status = "ok" if got["status"] == "ok" and is_finished(rs.run_dir) else "failed"
                if status == "failed":  # its paths are the client's now
                    failed = RunDir(rs.run_dir).failed
                    rec = json.loads(failed.read_text()) if failed.exists() else {}
                    runner.record_failure(rs, rec.get("exit_code", -1), rec.get(
                        "last_line", "the run did not finish on its worker"))
                results[rs] = RunResult(rs, status, got["wall"])
            if on_result:
                on_result(results[rs])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return [results[rs] for rs in specs]
