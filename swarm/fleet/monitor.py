"""What `swarm status` asks a running fleet, over the bus: its live processes and each robot's
last status, and a robot's knowledge (its last checkpoint, from its queryable).

It waits on messages, not on a clock of its own: the statuses are collected until every live
robot has reported or `wait` seconds have passed (an event set by the subscription), and the
keys of each fleet are its own `Keys` (the node's are never changed).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from swarm.bus.keys import Keys
from swarm.bus.node import Node
from swarm.protocol import RobotStatus


@dataclass
class FleetView:
    """One fleet as `swarm status` shows it."""

    name: str
    alive: list[tuple[str, str]]
    """(role, id) of its liveliness tokens."""
    statuses: dict[str, RobotStatus] = field(default_factory=dict)
    """Robot id -> its newest status seen."""


def fleet_view(node: Node, name: str, wait: float) -> FleetView | None:
    """The live processes of fleet `name` and its robots' last statuses (None when nothing of
    it is alive): listens until every live robot has reported, at most `wait` seconds."""
    keys = Keys(name)
    statuses: dict[str, RobotStatus] = {}
    lock = threading.Lock()
    robots: set[str] = set()
    everyone = threading.Event()

    def on_status(_key: str, st: RobotStatus) -> None:
        with lock:
            statuses[st.id] = st
            if robots and robots <= set(statuses):
                everyone.set()

    node.subscribe(keys.all_status(), RobotStatus, on_status)
    alive = node.alive_now(keys=keys)
    if not alive:
        return None
    with lock:
        robots.update(i for r, i in alive if r == "robot")
        if robots <= set(statuses):
            everyone.set()
    everyone.wait(wait)
    with lock:
        seen = dict(statuses)
    return FleetView(name, node.alive_now(keys=keys), seen)


def ask_knowledge(node: Node, name: str, robot_id: str, timeout: float) -> bytes | None:
    """Robot `robot_id` of fleet `name`'s last checkpoint, from its knowledge queryable (None
    when it does not answer within `timeout` s: not running, no checkpoint yet, or not allowed)."""
    replies = node.query(Keys(name).knowledge(robot_id), timeout=timeout)
    return replies[0][1] if replies else None
