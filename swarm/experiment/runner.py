"""`swarm experiment run`: every (condition, seed) as a lockstep run, J at a time.

Each run is `swarm up` in a process of its own writing to `OUT/runs/<condition>/seed-<seed>/`:
with the experiment's `engine = "inproc"` (the default) the world and every robot in that one
process (`swarm up --engine inproc`: the same events and knowledge as a fleet), with `"fleet"`
a real fleet with its own embedded router on a free port. A run is *finished* when its `summary.json` says
completed; finished runs are never run again, so an interrupted experiment resumes where it
stopped. A run that fails keeps its directory and logs, gets a `failed.json` naming the exit
code and the last line it printed, and is shown in the report; the next `run` of the directory
tries it again after moving the failed attempt aside (`seed-<seed>.failed-<k>`), so nothing
is lost.

The experiment record names the code that made its runs (`code`: the git commit of the checkout
the package runs from and a hash of its uncommitted changes to swarm/, world/ and configs/), and
a resumed experiment whose code differs is refused (`mixed_code` allows it), so the runs of one
report never silently come from two versions of the system.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from swarm import config as cfgmod
from swarm.bus.session import free_tcp_endpoint
from swarm.experiment.spec import Experiment
from swarm.fleet.spawn import PARENT_ENV, THREAD_ENV
from swarm.rundir import RunDir


@dataclass(frozen=True)
class RunSpec:
    """One (condition, seed) of an experiment."""

    condition: str
    seed: int
    run_dir: Path
    scenario_file: Path


@dataclass(frozen=True)
class RunResult:
    spec: RunSpec
    status: str
    """"done" (finished earlier), "ok" (finished now) or "failed"."""
    wall: float = 0.0
    """Wall seconds this invocation spent on it (0 for "done")."""


def run_path(out: Path, condition: str, seed: int) -> Path:
    return out / "runs" / condition / f"seed-{seed}"


def is_finished(run_dir: Path) -> bool:
    """Whether the run directory holds a completed run."""
    try:
        return bool(json.loads(RunDir(run_dir).summary.read_text()).get("completed"))
    except (FileNotFoundError, json.JSONDecodeError):
        return False


def code_version() -> dict | None:
    """{"commit", "changes"} of the git checkout this package runs from (changes: a hash of the
    uncommitted diff of swarm/, world/ and configs/, None when clean); None outside a checkout."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        def git(*args: str) -> bytes:
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                                  check=True, timeout=30).stdout

        commit = git("rev-parse", "HEAD").decode().strip()
        diff = git("diff", "HEAD", "--", "swarm", "world", "configs")
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "changes": hashlib.sha1(diff).hexdigest()[:12] if diff else None}


def _code_name(code: dict) -> str:
    return code["commit"][:10] + (f" + changes {code['changes']}" if code.get("changes") else "")


def experiment_record(exp: Experiment) -> dict:
    """What `report` needs to rebuild everything from the output directory alone."""
    return {
        "name": exp.name, "description": exp.description, "source": str(exp.path),
        "scenario": str(exp.scenario_path), "seeds": list(exp.seeds),
        "conditions": {c.name: c.overrides for c in exp.conditions},
        "sim_seconds": exp.sim_seconds, "episodes": exp.episodes,
        "until_explored": exp.until_explored, "max_sim_seconds": exp.max_sim_seconds,
        "compare": list(exp.compare or []),
        "metrics": list(exp.metrics), "plots": list(exp.plots), "thesis": exp.thesis,
        "max_episode_index": exp.max_episode_index,
    }


def prepare(exp: Experiment, out: Path, mixed_code: bool = False) -> list[RunSpec]:
    """Write the experiment record and each condition's scenario; the runs to consider. An
    experiment directory made by other code is refused unless `mixed_code`."""
    from swarm.errors import ConfigError

    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    record = out / "experiment.json"
    code = code_version()
    if record.exists():
        old = json.loads(record.read_text())
        old_seeds = set(old.get("seeds", []))
        # more seeds may be added to an experiment directory; conditions must stay the same
        if old.get("conditions") != {c.name: c.overrides for c in exp.conditions}:
            raise ConfigError(f"{out} holds experiment {old.get('name')!r} with other conditions; "
                              "use another --out")
        made_by = old.get("code")
        if made_by is not None and code is not None and made_by != code and not mixed_code:
            raise ConfigError(f"{out} was made by code {_code_name(made_by)}, this is "
                              f"{_code_name(code)}: finish it with that code (e.g. a git worktree "
                              "of that commit), use another --out, or pass --mixed-code")
        if mixed_code and made_by is not None and made_by != code:
            code = {**(code or {}), "mixed": True}
        exp_seeds = sorted(old_seeds | set(exp.seeds))
    else:
        exp_seeds = list(exp.seeds)
    data = experiment_record(exp)
    data["seeds"] = exp_seeds
    data["code"] = code
    record.write_text(json.dumps(data, indent=2))
    scenarios = {}
    for c in exp.conditions:
        scenarios[c.name] = scen = out / "scenarios" / f"{c.name}.toml"
        scen.write_text(cfgmod.dumps_toml(cfgmod.to_dict(c.scenario)))
    # seed by seed, every condition of a seed together: an experiment stopped early has all
    # conditions for the seeds it covers, so what finished can be compared
    return [RunSpec(c.name, s, run_path(out, c.name, s), scenarios[c.name])
            for s in exp.seeds for c in exp.conditions]


def _up_argv(exp: Experiment, rs: RunSpec, engine: str | None = None) -> list[str]:
    argv = [sys.executable, "-m", "swarm", "up", str(rs.scenario_file), "--seed", str(rs.seed),
            "--run-dir", str(rs.run_dir), "--quiet"]
    if (engine or exp.engine) == "inproc":
        argv += ["--engine", "inproc"]
    else:
        argv += ["--listen", free_tcp_endpoint()]
    if exp.episodes is not None:
        argv += ["--episodes", str(exp.episodes), "--sim-seconds", str(exp.max_sim_seconds)]
    elif exp.until_explored:
        argv += ["--until-explored", "--sim-seconds", str(exp.max_sim_seconds)]
    else:
        argv += ["--sim-seconds", str(exp.sim_seconds)]
    return argv


def set_aside(run_dir: Path) -> None:
    """Move a failed attempt out of the way (`seed-<seed>.failed-<k>`), keeping it."""
    if not run_dir.exists():
        return
    k = 1
    while run_dir.with_name(f"{run_dir.name}.failed-{k}").exists():
        k += 1
    run_dir.rename(run_dir.with_name(f"{run_dir.name}.failed-{k}"))


def run_one(exp: Experiment, rs: RunSpec, engine: str | None = None) -> RunResult:
    """Run one (condition, seed) with the experiment's engine (or `engine`); record a failure
    instead of raising."""
    set_aside(rs.run_dir)
    rs.run_dir.mkdir(parents=True)
    # `swarm up` asks for SIGTERM when this process dies (and stops its fleet cleanly), so a
    # killed runner leaves no fleet running; PR_SET_PDEATHSIG follows the starting thread, which
    # waits for the run
    env = {**os.environ, **THREAD_ENV, PARENT_ENV: str(os.getpid())}
    t0 = time.monotonic()
    up_log = RunDir(rs.run_dir).up_log
    for attempt in range(2):  # a free port can be taken between probing and binding
        with open(up_log, "w") as log:
            proc = subprocess.run(_up_argv(exp, rs, engine), stdout=log, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL, env=env)
        text = up_log.read_text()
        if proc.returncode == 2 and "address already in use" in text and attempt == 0:
            continue
        break
    wall = time.monotonic() - t0
    if proc.returncode == 0 and is_finished(rs.run_dir):
        return RunResult(rs, "ok", wall)
    lines = [ln for ln in text.splitlines() if ln.strip()]
    record_failure(rs, proc.returncode, lines[-1] if lines else "")
    return RunResult(rs, "failed", wall)


def record_failure(rs: RunSpec, exit_code: int, last_line: str) -> None:
    """The run's `failed.json`: what the report lists and the next `run` retries."""
    rd = RunDir(rs.run_dir)
    rd.failed.write_text(json.dumps({
        "condition": rs.condition, "seed": rs.seed, "exit_code": exit_code,
        "last_line": last_line, "log": str(rd.up_log), "logs": str(rd.logs)}, indent=2))


def plan(exp: Experiment, out: Path, conditions: Sequence[str] | None = None,
         on_result: Callable[[RunResult], None] | None = None, mixed_code: bool = False
         ) -> tuple[list[RunSpec], dict[RunSpec, RunResult], list[RunSpec]]:
    """(the runs to consider, the finished ones as "done" results, the ones still to make);
    `on_result` hears of each finished one. Shared by the local and the Dask executor."""
    specs = prepare(exp, out, mixed_code)
    if conditions:
        specs = [rs for rs in specs if rs.condition in set(conditions)]
    results: dict[RunSpec, RunResult] = {}
    todo = []
    for rs in specs:
        if is_finished(rs.run_dir):
            results[rs] = RunResult(rs, "done")
            if on_result:
                on_result(results[rs])
        else:
            todo.append(rs)
    return specs, results, todo


def run_experiment(exp: Experiment, out: Path, jobs: int,
                   on_result: Callable[[RunResult], None] | None = None,
                   conditions: Sequence[str] | None = None,
                   engine: str | None = None, mixed_code: bool = False) -> list[RunResult]:
    """Run what is not finished yet, at most `jobs` at a time; results in plan order. With
    `conditions`, only the runs of those conditions (the others stay "not run"); `engine`
    overrides the experiment's; `mixed_code` resumes a directory made by other code."""
    specs, results, todo = plan(exp, out, conditions, on_result, mixed_code)
    lock = threading.Lock()

    def work(rs: RunSpec) -> None:
        r = run_one(exp, rs, engine)
        with lock:
            results[rs] = r
            if on_result:
                on_result(r)

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for f in [pool.submit(work, rs) for rs in todo]:
            f.result()
    return [results[rs] for rs in specs]
