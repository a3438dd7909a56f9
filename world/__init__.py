"""The physical world: the only package that imports PyBullet (DESIGN.md, "Processes").

`Simulation` (world.sim) is the whole API the world process and the CLI use; the modules below
it hold one concept each: `arena` (floor, walls, bases, objects, free places), `body` (robot
bodies from morphologies), `gripper` (jaws, grasp, lift), `perception` (robot-centric sensing,
pure numpy), `rules` (deliveries), `render` (headless PNG), `bench` (speed measurement) and
`engine` (PyBullet itself, imported without its build banner).

Importing the package is cheap: it does not import PyBullet. `world.Simulation` is resolved on
first use (PEP 562), and so is PyBullet, by whichever world module needs it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from world.sim import Simulation

__all__ = ["Simulation"]


def __getattr__(name: str) -> object:
    if name == "Simulation":
        from world.sim import Simulation

        return Simulation
    raise AttributeError(f"module 'world' has no attribute {name!r}")
