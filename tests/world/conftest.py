"""Fixtures for the world tests: small scenarios and simulations that are always closed."""

from __future__ import annotations

import numpy as np
import pytest

from swarm.config import Scenario, from_dict
from swarm.protocol import Command, WorldEvent


def build_scenario(robots: list[dict], objects: list[dict] = (), bases: list[dict] = (),
                   **world) -> Scenario:
    """A scenario from plain tables (robots need an id; everything else has defaults)."""
    return from_dict({"world": {"objects": list(objects), "bases": list(bases), **world},
                      "robots": list(robots)})


@pytest.fixture
def make_scenario():
    """Factory: make_scenario(robots, objects=(), bases=(), **world) → a Scenario."""
    return build_scenario


@pytest.fixture
def make_sim():
    """Factory: make_sim(robots, objects=(), bases=(), seed=0, **world) → a Simulation."""
    from world.sim import Simulation

    sims = []

    def make(robots, objects=(), bases=(), seed=0, **world):
        sim = Simulation(build_scenario(robots, objects, bases, **world),
                         np.random.default_rng(seed))
        sims.append(sim)
        return sim

    yield make
    for sim in sims:
        sim.close()


def run(sim, ticks: int, commands: dict[str, Command] | None = None) -> list[WorldEvent]:
    """Apply `commands` (robot id → command) every tick for `ticks` ticks; all events."""
    events = []
    for _ in range(ticks):
        for rid, cmd in (commands or {}).items():
            sim.apply(rid, cmd)
        events += sim.step()
    return events


@pytest.fixture
def drive():
    return run
