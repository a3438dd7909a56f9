"""Synthetic perceptions for the motivation tests (robot-centric, as the world sends them)."""

from __future__ import annotations

from swarm.protocol import Perception, SeenBase, SeenObject, SelfState, WorldEvent


def obj(x: float, y: float, i: int = 0) -> SeenObject:
    return SeenObject(i, "cylinder", 0.12, 0.18, 1.0, 0.6, x, y, 0.09, 0.0)


def perception(t: float = 0.0, objects=(), bases=(), events=(), tick: int | None = None) -> Perception:
    tick = round(t * 10) if tick is None else tick
    return Perception(tick, t, SelfState(0.0, 0.0, "open", False, False),
                      objects=tuple(objects), bases=tuple(bases), events=tuple(events))


def base(x: float, y: float, id: str = "yellow") -> SeenBase:
    return SeenBase(id, x, y, 0.5)


def event(kind: str, robot: str = "r1", object: int = 0, base: str = "", t: float = 0.0) -> WorldEvent:
    return WorldEvent(kind, round(t * 10), t, robot, object, base)
