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
- the thesis heuristics (failure + transition + reward + simplification, §7.2 defaults) starting
  from one region, with split groups cut into connected parts (swarm/strategy/connected.py).
  They find a shortest path in most runs but not all. Measured over seeds 0-15 at 40 episodes:
  14/16 in the 6 x 5 maze, 12/16 in the 10 x 8 maze (without the connected parts: about 20/24
  and 10/24 — a region made of a patch near the start and one near the goal kept a value
  inflated by its rare successor next to the goal, its neighbour's greedy action led back into
  it, and QVar, Eq. 5.25, weighted by P, stayed far below theta_TV). The remaining failures are
  regions whose greedy action is deterministic into a neighbour on a detour (two steps longer)
  or a 2-cycle that neither QVar nor the failure rate can see. We assert the rates are not
  lost: the small maze's over seeds 0-7 (8/8, one seed of slack), the large one's over seeds
  0-15 (10/16 before `split_evidence = "region"`, 11/16 with it; over seeds 0-7 alone the two
  were 6/8 and 5/8, a draw of eight is too small to tell a rate of 62 % from one of 75 %). The
  thesis shows one run per maze (Fig. 5.5).
- a fixed fine abstraction, one region per cell, plugged in as a heuristic (the `Heuristic`
  interface at work): every seed and both maze sizes find a shortest path.
"""

from __future__ import annotations

import numpy as np
import pytest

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


@pytest.mark.timeout(900)  # 90 s quiet, past pytest's 300 s on 2 busy cores
@pytest.mark.parametrize("size, max_steps, seeds, expected",
                         [((6, 5, 2), 200, 8, 7), ((10, 8, 3), 300, 16, 11)])
def test_thesis_heuristics_learn_a_shortest_path_in_most_runs(size, max_steps, seeds, expected):
    maze = LMaze(*size)
    found, regions = 0, []
    for seed in range(seeds):
        strategy = learn(maze, seed, 40, max_steps=max_steps)
        path = greedy_path(strategy, maze)
        found += path[-1] == maze.goal and len(path) - 1 == maze.shortest
        regions.append(strategy.n_regions)
    print(f"heuristics {maze.w}x{maze.h}: shortest path in {found}/{seeds} seeds; regions {regions} "
          f"of {len(maze.free)} cells")
    # a shortest path of an L maze moves only east and south: the same strategy in both sizes
    # deterministic: the fixed seeds give exactly this many; a change that moves it says why
    assert found == expected
    assert max(regions) <= 0.6 * len(maze.free)  # coarser than one region per cell
