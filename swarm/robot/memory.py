"""Where the bases are when they are out of view: a robot's memory of the bases it has seen,
carried along by its own odometry (`robots.sensor.memory`; ours, the thesis is silent).

§8.6.1: "the black base is farther away and thus more difficult and unlikely to reach". On our
three-base field the sensor sees 5.25 m (configs/ctf3.toml), so black is in view from about a
fifth of the places where objects are picked up. Without memory a base out of view cannot be
approached at all ("approach black" circles and gives up, `why = "blind"`), and the state of
§8.6 (the held object's closest goal and its index, swarm/preprocess.py) cannot tell whether
black can be reached from here. Measured in an exact replay of `ch8_three_bases`, imitation,
seed 1, 2,000 s: 76 of 80 carries to black ended blind, and the robots holding an object chose
the four actions about evenly (black 96, red 114, yellow 92, "approach object" 173) — no policy
over these states can prefer black when four tries in five fail for want of sight.

A robot on wheels knows how it moved (the perception's own forward speed v and yaw rate w), so
it can keep what it saw: every base it has seen stays in its perception at the place where it
last saw it, moved each tick by the robot's own motion (dead reckoning, the mean of the last two
(v, w) over the tick), until it sees it again. So black stays hard to *find* (a robot must first
come near it, or see a robot carry there), but once found it can be reached again from
anywhere, as the thesis' robots could. Bases seen now come first, in the world's order, then the
remembered ones in the order they were first seen. The memory is not kept in checkpoints: a
restarted robot has to look again.
"""

from __future__ import annotations

import math
from dataclasses import replace

from swarm.protocol import Perception, SeenBase


class BaseMemory:
    """The bases a robot has seen, in its own frame (x forward, y left), dead-reckoned."""

    def __init__(self) -> None:
        self._where: dict[str, SeenBase] = {}
        self._last: tuple[float, float, float] | None = None  # (t, v, w) of the last perception

    def update(self, p: Perception) -> Perception:
        """`p` with every remembered base that is not in view added to its bases."""
        me = p.self_state
        if self._last is not None and self._where:
            t0, v0, w0 = self._last
            self._move(p.t - t0, 0.5 * (v0 + me.v), 0.5 * (w0 + me.w))
        self._last = (p.t, me.v, me.w)
        seen = {b.id for b in p.bases}
        for b in p.bases:
            self._where[b.id] = b
        out = [b for bid, b in self._where.items() if bid not in seen]
        return replace(p, bases=(*p.bases, *out)) if out else p

    def _move(self, dt: float, v: float, w: float) -> None:
        """Carry the remembered places into the robot's frame after it drove v and turned w for dt."""
        if dt <= 0.0:
            return
        th = w * dt
        dx, dy = v * dt * math.cos(0.5 * th), v * dt * math.sin(0.5 * th)  # midpoint of the arc
        c, s = math.cos(th), math.sin(th)
        for bid, b in self._where.items():
            x, y = b.x - dx, b.y - dy
            self._where[bid] = replace(b, x=c * x + s * y, y=-s * x + c * y)

    @property
    def known(self) -> tuple[str, ...]:
        """Ids of the bases seen so far, in the order they were first seen."""
        return tuple(self._where)
