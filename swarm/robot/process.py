"""The robot process loop: perception from the bus → controller → command on the bus.

This is the only place where a robot's layers meet Zenoh: a thin adapter around the pure
`Robot` core (swarm/robot/core.py), which decides the command, when a status is due and when a
checkpoint is. The loop blocks on its perception queue; in realtime mode it skips to the newest
perception when it falls behind. Time is read from `Perception.t` only.

Its knowledge can be asked for on the bus (DESIGN.md: `robot/{id}/knowledge`, a queryable on the
robot; `swarm status --knowledge ID`): the answer is the checkpoint it made last (the same bytes
as `knowledge/<id>.json`, also when it has no run directory), never its state mid-step, since
queries are answered on a Zenoh thread.
"""

from __future__ import annotations

import logging
import queue
import threading
from pathlib import Path

from swarm.bus.node import Node
from swarm.config import Scenario
from swarm.protocol import Perception
from swarm.robot import checkpoint
from swarm.robot.core import Robot, next_time  # noqa: F401 (next_time: re-exported)

log = logging.getLogger(__name__)


class RobotProcess:
    """One robot on the bus: receive a perception, step the `Robot`, publish what it returns."""

    def __init__(self, scenario: Scenario, robot_id: str, node: Node, seed: int,
                 restarts: int = 0, run_dir: Path | None = None):
        self.cfg = scenario.robot(robot_id)
        self.id = robot_id
        self.node = node
        self.robot = Robot(scenario, robot_id, seed)
        self.robot.restarts = restarts
        self.controller = self.robot.controller
        self.motivation = self.robot.motivation
        self._ckpt = checkpoint.path_for(run_dir, robot_id) if run_dir is not None else None
        if self._ckpt is not None:
            self._restore()
        self.lockstep = scenario.world.clock == "lockstep"
        keys = node.keys
        self._perceptions = node.subscribe_queue(keys.perception(robot_id), Perception)
        self._cmd = node.publisher(keys.cmd(robot_id), lossless=self.lockstep)
        self._status = node.publisher(keys.status(robot_id), lossless=False)
        self._recognition = node.publisher(keys.recognition(robot_id), lossless=False)
        self._snapshot: bytes | None = None
        """The last checkpoint's bytes: what the knowledge queryable answers (None before it)."""
        node.serve(keys.knowledge(robot_id), lambda: self._snapshot)

    def _restore(self) -> None:
        loaded = checkpoint.load(self._ckpt, self.id)
        if loaded is None:
            return
        data = loaded.data
        if loaded.fallback is not None:
            self.robot.checkpoint_fallbacks = 1
            log.warning("robot %s: %s; continuing from the previous checkpoint %s (t = %.1f s)",
                        self.id, loaded.fallback, loaded.path, data["t"])
        self.robot.restore(data)
        log.info("robot %s continues from its checkpoint of t = %.1f s", self.id, data["t"])

    def save_checkpoint(self) -> None:
        """Write the robot's knowledge to its run directory (atomically), and keep it for the
        knowledge queryable."""
        raw = checkpoint.save_knowledge(self.robot, self._ckpt)
        if raw is not None:
            self._snapshot = raw

    def _next(self, timeout: float) -> Perception | None:
        try:
            _, p = self._perceptions.get(timeout=timeout)
        except queue.Empty:
            return None
        if not self.lockstep:  # realtime: act on the newest perception only
            while True:
                try:
                    _, p = self._perceptions.get_nowait()
                except queue.Empty:
                    break
        return p

    def handle(self, p: Perception) -> None:
        """Run the robot on one perception and publish its command (and status)."""
        self.robot.dropped = self.node.drops.total
        step = self.robot.step(p)
        self._cmd.put(step.command)
        if step.checkpoint:
            self.save_checkpoint()
        if step.status is not None:
            self._status.put(step.status)
        for recognition in step.recognitions:
            self._recognition.put(recognition)

    def run(self, stop: threading.Event) -> None:
        """Serve perceptions until `stop` is set."""
        # Subscribed above, before the token: the world's first perception cannot be missed.
        self.node.declare_alive("robot", self.id)
        log.info("robot %s alive (%s controller)", self.id, self.controller.name)
        try:
            while not stop.is_set():
                p = self._next(0.2)
                if p is not None:
                    self.handle(p)
        finally:
            self.save_checkpoint()

