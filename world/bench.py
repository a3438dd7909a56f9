"""How fast the world runs: ticks per wall second and real-time factor (STYLE.md rule 12).

`bench_world` builds a scenario with N robots and N objects in an arena that grows with N,
drives every robot with a simple open-loop pattern (forward while weaving, now and then a turn
on the spot, the gripper closing and opening), steps the simulation and computes all
perceptions every tick, as the world process does in lockstep. Run `python -m world.bench` for
a table, or call it from `swarm bench`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from swarm.config import Scenario, from_dict
from swarm.protocol import Command
from world.sim import Simulation


def bench_scenario(n: int, seed: int = 0) -> Scenario:
    """N default robots and N objects of mixed shape and mass, two bases."""
    side = max(8.0, 1.6 * math.sqrt(2.0 * n))
    shapes = ("cylinder", "cube", "sphere")
    objects = [{"shape": shapes[k % 3], "width": 0.08 + 0.02 * (k % 5), "height": 0.18,
                "mass": 1.0 + 0.5 * (k % 7)} for k in range(n)]
    return from_dict({
        "scenario": {"name": f"bench-{n}", "seed": seed},
        "world": {"arena": {"size": [side, side]}, "objects": objects,
                  "bases": [{"id": "yellow", "position": [side / 2 - 1.0, side / 2 - 1.0]},
                            {"id": "blue", "position": [-side / 2 + 1.0, -side / 2 + 1.0],
                             "colour": [0.2, 0.3, 1.0]}]},
        "robots": [{"id": "r", "count": n}] if n > 1 else [{"id": "r1"}],
    })


def _command(i: int, tick: int) -> Command:
    """Open-loop pattern of robot i: weave forward, every 5 s turn on the spot, grip now and then."""
    phase = (tick + 7 * i) % 50
    if phase < 40:
        motor = (0.8, 0.6 * math.sin(0.05 * tick + i))
    else:
        motor = (0.0, 1.0 if i % 2 else -1.0)
    return Command(tick=tick, motor=motor, grip=(tick // 20 + i) % 3 == 0, led=math.sin(0.01 * tick))


def bench_world(robot_counts: list[int], seconds: float = 10.0, seed: int = 0) -> list[dict]:
    """Run each robot count for `seconds` of simulated time; one dict of figures per count.

    Keys: robots, objects, ticks, wall_s, ticks_per_s, rtf (simulated seconds per wall second),
    steps_per_s (physics substeps per wall second), perception_share (fraction of the wall time
    spent building perceptions), events.
    """
    results = []
    for n in robot_counts:
        scenario = bench_scenario(n, seed)
        rng = np.random.default_rng(seed)
        sim = Simulation(scenario, rng)
        try:
            ticks = max(1, round(seconds / scenario.world.control_period))
            ids = sim.robot_ids
            n_events = 0
            t_perc = 0.0
            start = time.perf_counter()
            for k in range(ticks):
                for i, rid in enumerate(ids):
                    sim.apply(rid, _command(i, k))
                n_events += len(sim.step())
                t0 = time.perf_counter()
                sim.perceptions()
                t_perc += time.perf_counter() - t0
            wall = time.perf_counter() - start
        finally:
            sim.close()
        results.append({
            "robots": n, "objects": n, "ticks": ticks, "wall_s": wall,
            "ticks_per_s": ticks / wall,
            "rtf": ticks * scenario.world.control_period / wall,
            "steps_per_s": ticks * sim.substeps / wall,
            "perception_share": t_perc / wall, "events": n_events,
        })
    return results


def main() -> None:  # pragma: no cover - a console helper
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("counts", nargs="*", type=int, default=[1, 10, 20, 50])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{'robots':>6} {'ticks/s':>9} {'rtf':>7} {'steps/s':>9} {'perception':>10}")
    for r in bench_world(args.counts, args.seconds, args.seed):
        print(f"{r['robots']:>6} {r['ticks_per_s']:>9.1f} {r['rtf']:>6.1f}x {r['steps_per_s']:>9.0f} "
              f"{100 * r['perception_share']:>9.1f}%")


if __name__ == "__main__":  # pragma: no cover
    main()
