"""What the robot loop needs of a controller: Perception in, Command out, nothing of Zenoh.

The robot loop runs the motivation layer (§4) on every perception and hands its state to the
controller with the perception; the strategy and skill layers plug in here
(`controller = "learning"`) as another class with the same methods, and the loop in
`swarm.robot.process` stays untouched. The LED shows the motivation's well-being whatever the
controller (§4.3, §8.5).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from swarm.config import RobotConfig, Scenario
from swarm.errors import ConfigError
from swarm.motivation import MotivationState
from swarm.protocol import Command, Perception


class Controller(Protocol):
    """Turns one perception into one command. Pure: no I/O, no clock; time is `perception.t`."""

    name: str

    def step(self, perception: Perception, motivation: MotivationState) -> Command:
        """The command for this perception's tick, given the motivation layer's new state."""
        ...

    def state(self) -> str:
        """A short word for the live table and the status (e.g. "approach")."""
        ...

    def status_extra(self) -> dict[str, float]:
        """Numbers for RobotStatus.extra (regions, experience size, ... once layers exist)."""
        ...

    def knowledge(self) -> dict | None:
        """Everything learned, as plain JSON data for the robot's checkpoint (None: nothing)."""
        ...

    def restore(self, data: dict) -> None:
        """Continue from what `knowledge()` returned: everything it saved comes back."""
        ...


def make_controller(scenario: Scenario, robot: RobotConfig,
                    rng: np.random.Generator) -> Controller:
    """The controller named by `robot.controller`."""
    if robot.controller == "scripted":
        from swarm.robot.scripted import ScriptedController

        return ScriptedController(scenario, robot, rng)
    if robot.controller in ("learning", "observer"):
        from swarm.robot.learning import LearningController

        return LearningController(scenario, robot, rng, passive=robot.controller == "observer")
    if robot.controller == "explorer":
        from swarm.robot.explorer import ExplorerController

        return ExplorerController(scenario, robot, rng, rounds=robot.explore_rounds)
    raise ConfigError(f"robots.{robot.id}.controller: {robot.controller!r} is not allowed; "
                      "use 'scripted', 'learning', 'observer' or 'explorer'")
