"""Record and replay (issue 8): re-run a recorded lockstep run and check that it happens again;
draw a run as a top-down animation.

A lockstep run is a function of its resolved config and seed (DESIGN.md: one seed fans out to
the world and every robot; robots read time from perception only). `rerun` starts the same fleet
again from the run's `config.toml` (which holds the seed) for the same simulated time, in a new
run directory, and `first_difference` compares the two `events.jsonl` event by event, without
the wall clock. A run that was disturbed (a robot killed and restarted, garbage on the bus) or
that ran in realtime is not expected to replay, and the difference says where it went apart.

`animate` draws `truth.jsonl` (the world's ground truth, recorded by the supervisor every
`world.truth_every` ticks) over the arena, bases and objects of the config: robots as discs with
a heading tick, filled with the colour of their LED (well-being, Eq. 4.6: green when content,
red when not, §8.2), objects as grey squares or discs. matplotlib's Pillow writer makes the GIF.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from swarm import config as cfgmod
from swarm.errors import SwarmError
from swarm.rundir import BadLine, RunDir, read_jsonl

IGNORED = ("wall",)
"""Event fields that are not part of what happened (the wall clock)."""


@dataclass(frozen=True)
class Difference:
    index: int
    """Position in the event lists where they first differ."""
    recorded: dict | None
    replayed: dict | None

    def text(self) -> str:
        def show(e: dict | None) -> str:
            if e is None:
                return "nothing (the run ended)"
            return f"{e['kind']} at tick {e['tick']} (robot {e['robot'] or '-'}, object {e['object']}, " \
                   f"base {e['base'] or '-'}, detail {e['detail']})"
        return (f"events differ first at event {self.index + 1}: recorded {show(self.recorded)}, "
                f"replayed {show(self.replayed)}")


def read_events(path: Path) -> list[dict]:
    if not path.exists():
        raise SwarmError(f"{path}: no such file; give the run directory of a `swarm up`")
    try:
        events = read_jsonl(path, strict=True)
    except BadLine as e:
        raise SwarmError(str(e)) from None
    return [{k: v for k, v in ev.items() if k not in IGNORED} for ev in events]


def first_difference(recorded: list[dict], replayed: list[dict]) -> Difference | None:
    """The first event where the two runs differ, or None when they are the same."""
    for i, (a, b) in enumerate(zip(recorded, replayed, strict=False)):
        if a != b:
            return Difference(i, a, b)
    if len(recorded) != len(replayed):
        i = min(len(recorded), len(replayed))
        return Difference(i, recorded[i] if i < len(recorded) else None,
                          replayed[i] if i < len(replayed) else None)
    return None


def recorded_run(run_dir: Path) -> tuple[cfgmod.Scenario, dict]:
    """The resolved scenario and summary of a finished run; SwarmError if it cannot be replayed."""
    run_dir = Path(run_dir)
    rd = RunDir(run_dir)
    for path in (rd.config, rd.summary, rd.events):
        if not path.exists():
            raise SwarmError(f"{run_dir}: no {path.name}; give the directory of a finished `swarm up` run")
    sc = cfgmod.load(rd.config)
    summary = json.loads(rd.summary.read_text())
    if sc.world.clock != "lockstep":
        raise SwarmError(f"{run_dir}: a {sc.world.clock} run cannot be replayed; only lockstep runs are "
                         "reproducible")
    return sc, summary


def rerun(run_dir: Path, out: Path, listen: str | None = None) -> tuple[int, Difference | None]:
    """Run the recorded fleet again into `out`; its exit code and the first difference (or None)."""
    from swarm.fleet.supervisor import Supervisor

    sc, summary = recorded_run(run_dir)
    new = RunDir(out)
    if new.holds_run():
        raise SwarmError(f"--out {out} already holds a run ({new.events.name}); pick a new directory")
    new.logs.mkdir(parents=True, exist_ok=True)
    code = Supervisor(sc, out, seed=sc.scenario.seed, sim_seconds=float(summary["sim_seconds"]),
                      listen=listen).run()
    recorded = read_events(RunDir(run_dir).events)
    return code, first_difference(recorded, read_events(new.events))


def read_truth(path: Path) -> list[dict]:
    if not path.exists():
        raise SwarmError(f"{path}: no recorded truth (runs record it since this version)")
    out = read_jsonl(path)
    if not out:
        raise SwarmError(f"{path}: no truth records")
    return out


def led_colour(led: float) -> tuple[float, float, float]:
    """Well-being to an RGB colour: green when >= 0, red below, paler near 0 (tanh scale)."""
    a = math.tanh(abs(led) / 50.0)
    return (1.0 - 0.7 * a, 1.0, 1.0 - 0.7 * a) if led >= 0 else (1.0, 1.0 - 0.8 * a, 1.0 - 0.8 * a)


def animate(run_dir: Path, gif: Path, max_frames: int = 200, fps: int = 10) -> int:
    """Write a top-down GIF of the run from its recorded truth; the number of frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle, Rectangle

    rd = RunDir(run_dir)
    sc = cfgmod.load(rd.config)
    truth = read_truth(rd.truth)
    step = max(1, math.ceil(len(truth) / max_frames))
    frames = truth[::step]
    sx, sy = sc.world.arena.size
    fig, ax = plt.subplots(figsize=(4.0, 4.0 * sy / sx), dpi=80)
    ax.set_xlim(-sx / 2, sx / 2)
    ax.set_ylim(-sy / 2, sy / 2)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for b in sc.world.bases:
        ax.add_patch(Circle(b.position, b.radius, color=b.colour, alpha=0.5, lw=0))
    shapes = dict(enumerate(o for o in sc.world.objects for _ in range(o.count)))  # ids as the world counts
    radius = {r.id: max(r.morphology.chassis[:2]) / 2 for r in sc.robots}
    title = ax.set_title("", fontsize=8)
    dynamic: list = []

    def draw(rec: dict):
        for artist in dynamic:
            artist.remove()
        dynamic.clear()
        for oid, x, y, _z in rec["objects"]:
            o = shapes.get(oid)
            w = o.width if o else 0.12
            patch = (Circle((x, y), w / 2, color="0.35") if o is None or o.shape != "cube"
                     else Rectangle((x - w / 2, y - w / 2), w, w, color="0.35"))
            dynamic.append(ax.add_patch(patch))
        for rid, x, y, yaw, led in rec["robots"]:
            r = radius.get(rid, 0.15)
            dynamic.append(ax.add_patch(Circle((x, y), r, facecolor=led_colour(led), edgecolor="k", lw=0.8)))
            dynamic.append(ax.plot([x, x + r * math.cos(yaw)], [y, y + r * math.sin(yaw)], "k-", lw=1)[0])
            dynamic.append(ax.text(x, y + r + 0.05, rid, fontsize=6, ha="center"))
        title.set_text(f"{sc.scenario.name}  t = {rec['t']:.0f} s")
        return dynamic

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    gif.parent.mkdir(parents=True, exist_ok=True)
    anim.save(str(gif), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return len(frames)
