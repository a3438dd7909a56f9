"""A small collect-and-deliver SMDP in continuous observations, shaped like §8.6.1's task.

Observation (as `collect_observation`): (distance to the nearest object, that object's distance
to its nearest goal, index of that goal); holding an object makes the first 0. Actions:
0 fetch the nearest object (not holding: 4-8 s, reward 10, then holding; holding: it fails
in 0.1 s, nothing changes), 1 and 2 two cheap bases near the objects (holding: 3-5 s,
reward 20, then not holding; empty-handed: 3-5 s, nothing), 3 the rich base far away
(holding: 25-35 s, reward 10,000, but it fails 30 % of the time, the object lost;
empty-handed: 25-35 s, nothing). The excitation of
the drive is a constant reward rate of -0.1 per second (§8.6.1 with our drive). With
`interference` another agent takes the object away that often during a carry (the carry fails,
nothing held). Pure: the generator passed in is the only randomness.
"""

from __future__ import annotations

import numpy as np

FETCH, CHEAP_A, CHEAP_B, RICH = range(4)
EXCITATION = -0.1


class CarryWorld:
    def __init__(self, rng: np.random.Generator, interference: float = 0.0,
                 rich_failure: float = 0.3):
        self.rng = rng
        self.interference = interference
        self.rich_failure = rich_failure
        self.holding = False
        self.obs = self._observe()

    def _observe(self) -> np.ndarray:
        r = self.rng
        if self.holding:
            return np.array([0.0, r.uniform(0.5, 3.0), float(r.integers(2))])
        return np.array([r.uniform(0.3, 3.0), r.uniform(0.5, 3.0), float(r.integers(2))])

    def holding_observations(self, n: int) -> np.ndarray:
        r = self.rng
        return np.stack([np.zeros(n), r.uniform(0.5, 3.0, n), r.integers(2, size=n).astype(float)], 1)

    def step(self, a: int) -> tuple[np.ndarray, float, tuple[float, float], bool]:
        """Run action a: (next observation, duration, (r, rho), failed)."""
        r = self.rng
        reward, failed = 0.0, False
        if a == FETCH:
            if self.holding:
                # nothing to seize: the skill fails at once, nothing moves (swarm/robot/skills.py)
                return self.obs.copy(), 0.1, (0.0, EXCITATION), True
            else:
                d = r.uniform(4.0, 8.0)
                self.holding, reward = True, 10.0
        elif a in (CHEAP_A, CHEAP_B):
            d = r.uniform(3.0, 5.0)
            if self.holding:
                if r.random() < self.interference:
                    failed = True
                else:
                    reward = 20.0
                self.holding = False
        else:
            d = r.uniform(25.0, 35.0)
            if self.holding:
                if r.random() < self.rich_failure or r.random() < self.interference:
                    failed = True
                else:
                    reward = 10_000.0
                self.holding = False
        self.obs = self._observe()
        return self.obs, d, (reward, EXCITATION), failed


def demonstration(rng: np.random.Generator, steps: int = 6) -> tuple:
    """An imported episode (Fig. 8.9) of a demonstrator fetching and delivering at random bases
    (failures not seen, §8.5): observations, actions, durations, reward splits."""
    w = CarryWorld(rng)
    obs, acts, durs, rews = [w.obs], [], [], []
    for _ in range(steps):
        a = FETCH if not w.holding else int(rng.integers(1, 4))
        o, d, rr, _ = w.step(a)
        obs.append(o)
        acts.append(a)
        durs.append(d)
        rews.append(rr)
    return np.array(obs), acts, durs, rews
