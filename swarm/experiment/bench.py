"""`swarm bench experiment`: what a simulated hour costs, per engine, and the whole machine's rate.

Runs one-condition experiments through the real runner (`swarm up` per run): a single robot
(ctf1) and a 5-robot fleet (ctf3 with five scripted robots), one seed each, and the §8.6.1
condition the thesis' claims rest on — six learning and imitating robots on ctf3 — with `jobs`
seeds at a time, as `swarm experiment run --jobs` would. For each engine ("fleet": a router, a
world and a process per robot; "inproc": one process per run) it reports the wall time per
simulated hour, the runner's overhead per run (process start-up, router, robots coming alive,
shutdown, summary = wall time of the run − the run's own wall time) and, for the batch, the
simulated seconds the machine makes per wall second with all jobs together.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from swarm import config as cfgmod
from swarm.experiment import runner, spec
from swarm.fleet.bench import scale_scenario
from swarm.rundir import RunDir

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _experiment(tmp: Path, sc: cfgmod.Scenario, name: str, sim_seconds: float, seeds: int = 1,
                overrides: str = '"world.respawn" = true') -> spec.Experiment:
    scen = tmp / f"{name}.toml"
    scen.write_text(cfgmod.dumps_toml(cfgmod.to_dict(sc)))
    path = tmp / f"{name}-experiment.toml"
    path.write_text(f'[experiment]\nname = "{name}"\nscenario = "{scen}"\nseeds = {seeds}\n'
                    f'sim_seconds = {sim_seconds}\n[conditions.base]\n{overrides}\n')
    return spec.load(path)


LEARNING = ('"robots.*.controller" = "learning"\n"robots.*.skills" = "scripted"\n'
            '"robots.*.imitation" = true\n"robots.*.strategy.horizon" = 2000')
"""The `imitation` condition of configs/experiments/ch8_three_bases.toml."""


def bench_experiment(sim_seconds: float = 120.0, configs: Path = CONFIGS,
                     engines: tuple[str, ...] = ("fleet", "inproc"), jobs: int = 2,
                     learning_seconds: float | None = None) -> list[dict]:
    """Rows: fleet, engine, robots, jobs, sim_seconds, wall_per_sim_hour_s, overhead_s,
    machine_rate (simulated seconds per wall second, all jobs together)."""
    learning_seconds = sim_seconds if learning_seconds is None else learning_seconds
    cases = [("ctf1", cfgmod.load(configs / "ctf1.toml"), 1, sim_seconds, '"world.respawn" = true'),
             ("ctf3x5", scale_scenario(cfgmod.load(configs / "ctf3.toml"), 5), 1, sim_seconds,
              '"world.respawn" = true'),
             ("ch8-learning-imitating", cfgmod.load(configs / "ctf3.toml"), jobs,
              learning_seconds, LEARNING)]
    rows = []
    with tempfile.TemporaryDirectory(prefix="swarm-bench-exp-") as t:
        tmp = Path(t)
        for name, sc, n_jobs, seconds, overrides in cases:
            for engine in engines:
                exp = _experiment(tmp, sc, f"{name}-{engine}", seconds, n_jobs, overrides)
                out = tmp / f"out-{name}-{engine}"
                t0 = time.monotonic()
                results = runner.run_experiment(exp, out, n_jobs, engine=engine)
                batch = time.monotonic() - t0
                bad = [r for r in results if r.status != "ok"]
                if bad:
                    raise RuntimeError(f"benchmark run {name} ({engine}) failed: see "
                                       f"{RunDir(bad[0].spec.run_dir).up_log}")
                walls = [json.loads(RunDir(r.spec.run_dir).summary.read_text())["wall_seconds"]
                         for r in results]
                own = sum(walls) / len(walls)
                rows.append({"fleet": name, "engine": engine, "robots": len(sc.robots),
                             "jobs": n_jobs, "sim_seconds": seconds,
                             "fleet_wall_s": round(own, 3),
                             "wall_per_sim_hour_s": round(own / seconds * 3600, 1),
                             "run_wall_s": round(sum(r.wall for r in results) / len(results), 3),
                             "overhead_s": round(sum(r.wall for r in results) / len(results) - own, 3),
                             "rtf": round(seconds / own, 2) if own else 0.0,
                             "machine_rate": round(n_jobs * seconds / batch, 2)})
    return rows
