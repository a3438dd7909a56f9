"""One robot without the bus: perception in, command out (the part of `RobotProcess` that is
the robot itself).

`Robot.step(p)` runs the motivation layer (§4) on the perception, sums the reward of Eq. 5.11
(the one reward sum: transition rewards plus reward rates times the step), hands the motivation
state to the controller and returns its command with the LED set to the well-being (§4.3, §8.5).
It also counts ticks and own deliveries. `RobotProcess` publishes what it returns; the
in-process runner (`swarm.fleet.inproc`) calls it directly. Pure: no zenoh, no clock, no files.
"""

from __future__ import annotations

from dataclasses import replace

from swarm.config import Scenario
from swarm.motivation import MotivationState
from swarm.motivation import build as build_motivation
from swarm.protocol import Command, Perception
from swarm.robot.controller import make_controller
from swarm.seeding import robot_rng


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
        self._last_t: float | None = None

    def step(self, p: Perception) -> Command:
        """The command for this perception (its LED the well-being)."""
        m = self.motivation.perceive(p, self.id)
        dt = 0.0 if self._last_t is None else p.t - self._last_t
        self._last_t = p.t
        self.reward += sum(m.r) + sum(m.rho) * dt
        cmd = replace(self.controller.step(p, m), led=m.wellbeing)
        self.ticks += 1
        self.led = cmd.led
        self.deliveries += sum(1 for e in p.events if e.kind == "delivered" and e.robot == self.id)
        self.last = m
        return cmd
