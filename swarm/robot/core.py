"""One robot without the bus: perception in, command out (the part of `RobotProcess` that is
the robot itself).

`Robot.step(p)` runs the motivation layer (§4) on the perception, sums the reward of Eq. 5.11
(the one reward sum: transition rewards plus reward rates times the step), hands the motivation
state to the controller and returns a `Step`: its command with the LED set to the well-being
(§4.3, §8.5), the status when one is due (every `status_period` simulated seconds) and whether a
checkpoint is due (every `checkpoint_period`), and the imitator's recognition when it made one
(for the view). Both grids are shifted by the robot's place in the
fleet, so that not every robot's status or checkpoint falls on the same tick. It also counts
ticks and own deliveries, and turns its knowledge into plain data and back (`knowledge`,
`restore`). `RobotProcess` publishes what `step` returns and writes the checkpoint; the in-process
engine (`swarm.fleet.inproc`) does the same without a bus. Pure: no zenoh, no clock, no files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from swarm.config import Scenario
from swarm.motivation import MotivationState
from swarm.motivation import build as build_motivation
from swarm.protocol import Command, Perception, Recognition, RobotStatus
from swarm.robot.controller import make_controller
from swarm.robot.memory import BaseMemory
from swarm.seeding import robot_rng

MAX_SEGMENTS = 1000
"""Longest timeline a published recognition carries (the newest stretches; the codec's bound)."""


def next_time(t: float, period: float, phase: float) -> float:
    """The first time after t on the grid (k + phase) * period, k an integer (a t that lies on
    the grid up to rounding counts as on it: 14.0 / 10 - 0.4 is 0.9999999999999999)."""
    return (math.floor(t / period - phase + 1e-9) + 1 + phase) * period


@dataclass(frozen=True)
class Step:
    """What one perception made of the robot."""

    command: Command
    status: RobotStatus | None = None
    """The robot's status, when one is due."""
    checkpoint: bool = False
    """Whether its knowledge is due to be saved (after this step)."""
    recognitions: tuple[Recognition, ...] = ()
    """Its imitator's recognitions made in this step, oldest first (for the view): an imitator
    can understand two traces in one step (demo.toml, seed 1: four of six robots did, r4's
    trace of 149.5-179.4 s being one of them; only the newer was handed on before)."""


class Robot:
    """Motivation + controller of one robot, seeded from the run's seed (seeding.py)."""

    def __init__(self, scenario: Scenario, robot_id: str, seed: int):
        self.cfg = scenario.robot(robot_id)
        self.id = robot_id
        self.index = scenario.robot_ids.index(robot_id)
        self.controller = make_controller(
            scenario, self.cfg, robot_rng(seed, len(scenario.robots), self.index))
        self.motivation = build_motivation(
            scenario.motivation, {b.id: b.value for b in scenario.world.bases})
        self.reward = 0.0
        """Reward received so far: sum of r + rho * dt over the steps (Eq. 5.11)."""
        self.deliveries = 0
        self.ticks = 0
        self.led = 0.0
        self.last: MotivationState | None = None
        self.last_perception: Perception | None = None
        self._last_t: float | None = None
        self.phase = self.index / len(scenario.robots)
        """Where in each status and checkpoint period this robot's fall (a fraction)."""
        self._next_status = 0.0
        self._next_ckpt = 0.0
        self.restarts = 0
        """How often the robot's process was restarted (the host says; for the status)."""
        self.dropped = 0
        """Messages its transport dropped (the host says; for the status)."""
        self.checkpoint_fallbacks = 0
        """1 when it started from the previous checkpoint because the newest was bad."""
        self.checkpoint_failures = 0
        """Checkpoint writes that failed (the host counts them)."""
        self._last_recognition: dict | None = None
        self.memory = BaseMemory() if self.cfg.sensor.memory else None
        """Where the bases it has seen are while out of view (`robots.sensor.memory`)."""

    def step(self, p: Perception) -> Step:
        """The command for this perception (its LED the well-being), the status if one is due,
        whether a checkpoint is due."""
        cmd = self.command(p)
        status = None
        if p.t >= self._next_status:
            self._next_status = next_time(p.t, self.cfg.status_period, self.phase)
            status = self.status()
        due = p.t >= self._next_ckpt
        if due:
            self._next_ckpt = next_time(p.t, self.cfg.checkpoint_period, self.phase)
        return Step(cmd, status, due, self.new_recognitions())

    def new_recognitions(self) -> tuple[Recognition, ...]:
        """The imitator's recognitions made since the last call, oldest first."""
        imitator = getattr(self.controller, "imitator", None)
        log = getattr(imitator, "log", None)
        if not log or log[-1] is self._last_recognition:
            return ()
        new = []
        for e in reversed(log):
            if e is self._last_recognition:
                break
            new.append(e)
        self._last_recognition = log[-1]
        t = float(self.last_perception.t)
        return tuple(
            Recognition(robot=self.id, t=t, demonstrator=str(e["demonstrator"]),
                        t_start=float(e["t_start"]), t_end=float(e["t_end"]),
                        timeline=tuple((float(a), float(b), lab or "")
                                       for a, b, lab in e["timeline"])[-MAX_SEGMENTS:],
                        imported=int(e["imported"]))
            for e in reversed(new))

    def status(self) -> RobotStatus:
        """Its status after the last step."""
        p, m = self.last_perception, self.last
        return RobotStatus(
            id=self.id, tick=p.tick, t=p.t, controller=self.controller.name,
            state=self.controller.state(), deliveries=self.deliveries, led=self.led,
            dropped=self.dropped, restarts=self.restarts,
            extra={"wellbeing": m.wellbeing, "mu": m.mu[m.active], "reward": self.reward,
                   "active_drive": float(m.active),
                   "checkpoint_fallbacks": float(self.checkpoint_fallbacks),
                   "checkpoint_failures": float(self.checkpoint_failures),
                   **self.controller.status_extra()})

    def knowledge(self) -> dict[str, Any]:
        """What a checkpoint keeps: the controller's knowledge and the motivation's state."""
        return {"controller": self.controller.knowledge(),
                "motivation": self.motivation.state.to_dict()}

    def restore(self, data: dict[str, Any]) -> None:
        """Continue from `knowledge()` (a checkpoint's data)."""
        if data.get("controller") is not None:
            self.controller.restore(data["controller"])
        self.motivation.restore(MotivationState.from_dict(data["motivation"]))

    def command(self, p: Perception) -> Command:
        """The command for this perception (its LED the well-being); no status or checkpoint."""
        if self.memory is not None:
            p = self.memory.update(p)
        m = self.motivation.perceive(p, self.id)
        dt = 0.0 if self._last_t is None else p.t - self._last_t
        self._last_t = p.t
        self.reward += sum(m.r) + sum(m.rho) * dt
        cmd = replace(self.controller.step(p, m), led=m.wellbeing)
        self.ticks += 1
        self.led = cmd.led
        self.deliveries += sum(1 for e in p.events if e.kind == "delivered" and e.robot == self.id)
        self.last = m
        self.last_perception = p
        return cmd
