"""`swarm bench experiment`: what a simulated hour costs, and the runner's own overhead per run.

Runs one-seed, one-condition experiments through the real runner (`swarm up` per run): a
single robot (ctf1) and a 5-robot fleet (ctf3 with five scripted robots). For each: the wall
time of the fleet from the world's start to its end, scaled to one simulated hour, and the
runner's overhead per run (process start-up, router, robots coming alive, shutdown, summary)
= wall time of the whole run − the fleet's own wall time.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from swarm import config as cfgmod
from swarm.experiment import runner, spec
from swarm.fleet.bench import scale_scenario

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _experiment(tmp: Path, sc: cfgmod.Scenario, name: str, sim_seconds: float) -> spec.Experiment:
    scen = tmp / f"{name}.toml"
    scen.write_text(cfgmod.dumps_toml(cfgmod.to_dict(sc)))
    path = tmp / f"{name}-experiment.toml"
    path.write_text(f'[experiment]\nname = "{name}"\nscenario = "{scen}"\nseeds = 1\n'
                    f'sim_seconds = {sim_seconds}\n[conditions.base]\n"world.respawn" = true\n')
    return spec.load(path)


def bench_experiment(sim_seconds: float = 120.0, configs: Path = CONFIGS) -> list[dict]:
    """Rows: fleet, robots, sim_seconds, fleet_wall_s, wall_per_sim_hour_s, overhead_s."""
    cases = [("ctf1", cfgmod.load(configs / "ctf1.toml")),
             ("ctf3x5", scale_scenario(cfgmod.load(configs / "ctf3.toml"), 5))]
    rows = []
    with tempfile.TemporaryDirectory(prefix="swarm-bench-exp-") as t:
        tmp = Path(t)
        for name, sc in cases:
            exp = _experiment(tmp, sc, name, sim_seconds)
            (rs,) = runner.prepare(exp, tmp / f"out-{name}")
            res = runner.run_one(exp, rs)
            if res.status != "ok":
                raise RuntimeError(f"benchmark run {name} failed: see {rs.run_dir / 'up.log'}")
            summ = json.loads((rs.run_dir / "summary.json").read_text())
            fleet_wall = summ["wall_seconds"]
            rows.append({"fleet": name, "robots": len(sc.robots), "sim_seconds": sim_seconds,
                         "fleet_wall_s": round(fleet_wall, 3),
                         "wall_per_sim_hour_s": round(fleet_wall / sim_seconds * 3600, 1),
                         "run_wall_s": round(res.wall, 3),
                         "overhead_s": round(res.wall - fleet_wall, 3),
                         "rtf": summ["rtf"]})
    return rows
