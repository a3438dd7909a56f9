"""The robot process loop: perception from the bus → controller → command on the bus.

This is the only place where a robot's layers meet Zenoh. The loop blocks on its perception
queue; in realtime mode it skips to the newest perception when it falls behind. Status goes out
about once per simulated `status_period`. Time is read from `Perception.t` only.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from pathlib import Path

from swarm.bus.node import Node
from swarm.config import Scenario
from swarm.motivation import MotivationState
from swarm.protocol import Perception, RobotStatus
from swarm.robot import checkpoint
from swarm.robot.core import Robot

log = logging.getLogger(__name__)


def next_time(t: float, period: float, phase: float) -> float:
    """The first time after t on the grid (k + phase) * period, k an integer (a t that lies on
    the grid up to rounding counts as on it: 14.0 / 10 - 0.4 is 0.9999999999999999)."""
    return (math.floor(t / period - phase + 1e-9) + 1 + phase) * period


class RobotProcess:
    """One robot on the bus."""

    def __init__(self, scenario: Scenario, robot_id: str, node: Node, seed: int,
                 restarts: int = 0, run_dir: Path | None = None):
        self.cfg = scenario.robot(robot_id)
        self.id = robot_id
        self.node = node
        index = scenario.robot_ids.index(robot_id)
        self._phase = index / len(scenario.robots)
        """Where in each status and checkpoint period this robot's fall (a fraction): spread
        over the fleet, not all on one tick, where they would delay every robot's command."""
        self.robot = Robot(scenario, robot_id, seed)
        self.controller = self.robot.controller
        self.motivation = self.robot.motivation
        self._ckpt = checkpoint.path_for(run_dir, robot_id) if run_dir is not None else None
        self._next_ckpt = 0.0
        self._last_p: Perception | None = None
        self.checkpoint_fallbacks = 0
        """1 when this process started from the previous checkpoint because the newest was bad."""
        self.checkpoint_failures = 0
        """Checkpoint writes that failed (the old checkpoint was kept)."""
        if self._ckpt is not None:
            self._restore()
        self.lockstep = scenario.world.clock == "lockstep"
        keys = node.keys
        self._perceptions = node.subscribe_queue(keys.perception(robot_id), Perception)
        self._cmd = node.publisher(keys.cmd(robot_id), lossless=self.lockstep)
        self._status = node.publisher(keys.status(robot_id), lossless=False)
        self.restarts = restarts
        self._next_status = 0.0

    def _restore(self) -> None:
        loaded = checkpoint.load(self._ckpt, self.id)
        if loaded is None:
            return
        data = loaded.data
        if loaded.fallback is not None:
            self.checkpoint_fallbacks = 1
            log.warning("robot %s: %s; continuing from the previous checkpoint %s (t = %.1f s)",
                        self.id, loaded.fallback, loaded.path, data["t"])
        if data["controller"] is not None and hasattr(self.controller, "restore"):
            self.controller.restore(data["controller"])
        self.motivation.restore(MotivationState.from_dict(data["motivation"]))
        log.info("robot %s continues from its checkpoint of t = %.1f s", self.id, data["t"])

    def save_checkpoint(self) -> None:
        """Write the robot's knowledge to its run directory (atomically)."""
        if self._ckpt is None or self._last_p is None:
            return
        knowledge = getattr(self.controller, "knowledge", None)
        try:
            checkpoint.save(self._ckpt, self.id, self._last_p.tick, self._last_p.t,
                            knowledge() if knowledge else None, self.motivation.state.to_dict())
        except checkpoint.CheckpointWriteError as e:
            self.checkpoint_failures += 1
            log.error("robot %s: %s; the previous checkpoint is kept (%d failed writes)",
                      self.id, e, self.checkpoint_failures)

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
        """Run the controller on one perception and publish its command (and status)."""
        cmd = self.robot.step(p)
        m = self.robot.last
        self._cmd.put(cmd)
        self._last_p = p
        if self._ckpt is not None and p.t >= self._next_ckpt:
            self._next_ckpt = next_time(p.t, self.cfg.checkpoint_period, self._phase)
            self.save_checkpoint()
        if p.t >= self._next_status:
            self._next_status = next_time(p.t, self.cfg.status_period, self._phase)
            self._status.put(RobotStatus(
                id=self.id, tick=p.tick, t=p.t, controller=self.controller.name,
                state=self.controller.state(), deliveries=self.robot.deliveries, led=cmd.led,
                dropped=self.node.drops.total, restarts=self.restarts,
                extra={"wellbeing": m.wellbeing, "mu": m.mu[m.active], "reward": self.robot.reward,
                       "active_drive": float(m.active),
                       "checkpoint_fallbacks": float(self.checkpoint_fallbacks),
                       "checkpoint_failures": float(self.checkpoint_failures),
                       **self.controller.status_extra()}))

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
