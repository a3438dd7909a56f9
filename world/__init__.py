"""The physical world: the only package that imports PyBullet (DESIGN.md, "Processes").

`Simulation` (world.sim) is the whole API the world process and the CLI use; the modules below
it hold one concept each: `arena` (floor, walls, bases, objects, free places), `body` (robot
bodies from morphologies), `gripper` (jaws, grasp, lift), `perception` (robot-centric sensing,
pure numpy), `rules` (deliveries), `render` (headless PNG) and `bench` (speed measurement).
"""

from __future__ import annotations

from world.sim import Simulation

__all__ = ["Simulation"]
