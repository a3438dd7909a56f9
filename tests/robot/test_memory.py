"""The robot's memory of the bases it has seen (swarm/robot/memory.py): pure tests on a unicycle,
and one in the real world (PyBullet) against its truth."""

from __future__ import annotations

import math

import pytest

from swarm.protocol import Perception, SeenBase, SelfState
from swarm.robot.memory import BaseMemory


def _percept(t, v, w, bases=()):
    return Perception(tick=round(t * 10), t=t, self_state=SelfState(v, w, "open", False, False),
                      bases=tuple(bases))


def _relative(pose, point):
    (x, y, yaw), (px, py) = pose, point
    dx, dy = px - x, py - y
    return math.cos(yaw) * dx + math.sin(yaw) * dy, -math.sin(yaw) * dx + math.cos(yaw) * dy


def test_a_base_out_of_view_stays_where_it_was_seen_as_the_robot_drives_and_turns():
    memory, pose, base = BaseMemory(), [0.0, 0.0, 0.0], (3.0, 1.0)
    v, w, dt = 0.4, 0.5, 0.1
    x, y = _relative(pose, base)
    p = memory.update(_percept(0.0, v, w, [SeenBase("black", x, y, 0.6)]))
    assert [b.id for b in p.bases] == ["black"]
    worst = 0.0
    for k in range(1, 200):  # 20 s on a circle of radius 0.8 m, never seeing the base again
        pose = [pose[0] + v * dt * math.cos(pose[2] + 0.5 * w * dt),
                pose[1] + v * dt * math.sin(pose[2] + 0.5 * w * dt), pose[2] + w * dt]
        p = memory.update(_percept(k * dt, v, w))
        (b,) = p.bases
        tx, ty = _relative(pose, base)
        worst = max(worst, math.hypot(b.x - tx, b.y - ty))
    assert worst < 1e-9  # exact on an arc of constant (v, w)
    assert memory.known == ("black",)


def test_bases_in_view_come_first_and_a_base_seen_again_is_where_it_is_seen():
    memory = BaseMemory()
    memory.update(_percept(0.0, 0.0, 0.0, [SeenBase("red", 1.0, 0.0, 0.6), SeenBase("black", 4.0, 0.0, 0.6)]))
    p = memory.update(_percept(0.1, 0.0, 0.0, [SeenBase("red", 1.0, 0.0, 0.6)]))
    assert [(b.id, b.x) for b in p.bases] == [("red", 1.0), ("black", 4.0)]
    p = memory.update(_percept(0.2, 0.0, 0.0, [SeenBase("black", 3.5, 0.2, 0.6)]))
    assert [(b.id, b.x, b.y) for b in p.bases] == [("black", 3.5, 0.2), ("red", 1.0, 0.0)]
    unchanged = _percept(0.3, 0.0, 0.0, [SeenBase("black", 3.5, 0.2, 0.6), SeenBase("red", 1.0, 0.0, 0.6)])
    assert memory.update(unchanged) is unchanged  # nothing to add: the perception itself


@pytest.mark.integration
def test_in_the_world_a_remembered_base_drifts_as_odometry_does():
    """A scripted robot on ctf3 with the 5.25-m sensor and memory, 300 s: whenever a base it has
    seen is out of view, its remembered place against PyBullet's truth. Dead reckoning drifts
    (wheels slip): within a minute of the last sight the error stays under a tenth of the
    base's distance (measured: median 2 %, at most 7 %); later it may grow (17 % after 100 s)."""
    from swarm import config as cfgmod
    from swarm.fleet.bench import scale_scenario
    from swarm.fleet.inproc import Lockstep

    # started anywhere (the measurement above; ctf3's robots now start in the lower field)
    sc = scale_scenario(cfgmod.load("configs/ctf3.toml"), 1, region=None)
    loop = Lockstep(sc, seed=3)
    (rid, robot), = loop.robots.items()
    assert robot.memory is not None
    bases = {b.id: b.position for b in sc.world.bases}
    errors, last_seen = [], {}
    try:
        for tick in range(3000):
            percs = loop.perceive()
            truth = loop.sim.truth()  # the poses this perception was taken at
            seen = {b.id for b in percs[rid].bases}
            last_seen.update(dict.fromkeys(seen, tick))
            loop.apply(rid, robot.step(percs[rid]).command)
            loop.advance()
            me = next(r for r in truth.robots if r.id == rid)
            for b in robot.last_perception.bases:
                if b.id not in seen and tick - last_seen[b.id] <= 600:
                    tx, ty = _relative((me.x, me.y, me.yaw), bases[b.id])
                    errors.append(math.hypot(b.x - tx, b.y - ty) / math.hypot(tx, ty))
    finally:
        loop.close()
    assert len(errors) > 500  # bases were out of view, and remembered
    assert max(errors) < 0.1 and sorted(errors)[len(errors) // 2] < 0.04
