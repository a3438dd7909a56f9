"""The L-shaped maze of §5.8 (Fig. 5.5): from S (upper left) to G (lower right) with north, east,
south and west.

The maze is pure code: free cells are the top `t` rows and the right `t` columns of a w x h grid
(an L lying on its side, the lower-left block is wall, as in Fig. 5.5 where the robot never visits
the lower left). A move into a wall leaves the robot where it is and is a failure (f = 1, the
skill "did not perform as expected", §5.5.2). Every move takes 1 s at a reward rate of -1
(rho); entering G pays the transition reward r = 100 and puts the robot back on S — the task
continues, as the robot's tasks do (§7: the object comes back after a delivery). The
observation is the cell (x, y).

Two abstractions:
- the thesis heuristics (failure + transition, §7.2 defaults) starting from one region. They find
  a shortest path in most runs but not all: an aliased region whose greedy action mostly leads
  into a neighbour that leads back (a 2-cycle) makes the rare successor near the goal too
  improbable for QVar (Eq. 5.25 weights by P), and nothing splits it. We assert the rate we
  measured (20/24 seeds at 40 episodes) is not lost: at least 6 of 8 seeds.
  In the larger maze (10 x 8) the heuristics find a shortest path in only about 40 % of the
  seeds (measured over 12 seeds: 5/12 at 40 and at 120 episodes; 3-7/12 with min_split_visits
  20 or 40, 6/12 with theta_TV = 0.02, 2/12 without simplification). Traced failure (seed 3):
  an early QVar split (interaction 104, values barely learned) clusters traces by Q alone and
  puts (8, 0) next to the goal into one region with (1, 0) near the start; a chain merge
  (Eq. 5.30) keeps it; the region's value is inflated by its rare successor next to the goal,
  the neighbour region's greedy action leads back into it (a 2-cycle), and with P = 0.05 for
  the informative successor QVar stays at 0.011, far below theta_TV = 0.2. The thesis shows one
  run per maze (Fig. 5.5); this gap is reported, not tested away.
- a fixed fine abstraction, one region per cell, plugged in as a heuristic (the `Heuristic`
  interface at work): every seed and both maze sizes find a shortest path.
"""

from __future__ import annotations

import numpy as np

from swarm.strategy import Strategy, StrategyConfig
from swarm.strategy.heuristics import Split

MOVES = ((0, -1), (1, 0), (0, 1), (-1, 0))  # north, east, south, west (y grows downwards)


class LMaze:
    def __init__(self, w: int, h: int, t: int) -> None:
        self.w, self.h = w, h
        self.free = {(x, y) for x in range(w) for y in range(h) if y < t or x >= w - t}
        self.start, self.goal = (0, 0), (w - 1, h - 1)
        self.shortest = (w - 1) + (h - 1)

    def step(self, pos: tuple[int, int], a: int) -> tuple[tuple[int, int], bool]:
        new = (pos[0] + MOVES[a][0], pos[1] + MOVES[a][1])
        return (new, False) if new in self.free else (pos, True)


class OneRegionPerCell:
    """A fixed fine abstraction: split any region holding more than one distinct observation."""

    name = "cells"

    def propose(self, model, region, rng):
        ids = model.abstraction.members(region)
        cells, which = np.unique(model.experience.observations(ids), axis=0, return_inverse=True)
        if len(cells) < 2:
            return None
        return Split(region, tuple(ids[which.ravel() == j] for j in range(len(cells))), "one per cell")


def learn(maze: LMaze, seed: int, episodes: int, heuristics=None, max_steps: int = 300) -> Strategy:
    rng = np.random.default_rng(seed)
    strategy = Strategy(2, 4, StrategyConfig(), heuristics=heuristics)
    pos = maze.start
    strategy.observe(np.array(pos, float))
    for _ in range(episodes):
        for _ in range(max_steps):
            a = strategy.act(np.array(pos, float), rng)
            pos, failed = maze.step(pos, a)
            reward = 0.0
            if pos == maze.goal:
                reward, pos = 100.0, maze.start
            strategy.observe(np.array(pos, float), (reward, -1.0), 1.0, failed, a, rng)
            if reward:
                break
    return strategy


def greedy_path(strategy: Strategy, maze: LMaze) -> list[tuple[int, int]]:
    pos, path = maze.start, [maze.start]
    while pos != maze.goal and len(path) <= 4 * maze.shortest:
        pos, _ = maze.step(pos, strategy.greedy_action(np.array(pos, float)))
        path.append(pos)
    return path


def test_fine_abstraction_learns_a_shortest_path_in_both_mazes():
    for maze in (LMaze(6, 5, 2), LMaze(10, 8, 3)):
        for seed in range(4):
            strategy = learn(maze, seed, 40, heuristics=[OneRegionPerCell()])
            path = greedy_path(strategy, maze)
            print(f"fine {maze.w}x{maze.h} seed {seed}: {strategy.n_regions} regions, {len(path) - 1} steps")
            assert path[-1] == maze.goal and len(path) - 1 == maze.shortest
            assert strategy.n_regions <= len(maze.free)


def test_thesis_heuristics_learn_a_shortest_path_in_most_runs():
    maze = LMaze(6, 5, 2)
    found, regions = 0, []
    for seed in range(8):
        strategy = learn(maze, seed, 40, max_steps=200)
        path = greedy_path(strategy, maze)
        found += path[-1] == maze.goal and len(path) - 1 == maze.shortest
        regions.append(strategy.n_regions)
    print(f"heuristics 6x5: shortest path in {found}/8 seeds; regions {regions}")
    assert found >= 6
    assert max(regions) < len(maze.free)  # coarser than one region per cell
