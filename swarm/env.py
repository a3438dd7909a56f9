"""The arena as a PettingZoo environment: train your own policies on our robots and scenarios.

    from swarm.env import SwarmEnv
    env = SwarmEnv("configs/ctf3.toml", sim_seconds=300)
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

A `ParallelEnv` over any scenario. It runs the one-process lockstep loop of `swarm up --engine
inproc` (`swarm.fleet.inproc.Lockstep`), tick for tick, so a seed gives the run `swarm up` gives:

- agents: the scenario's robot ids, less those named in `thesis` (run by the thesis' tower of
  their config, as in a fleet: `SwarmEnv(path, thesis=["b1"])` lets a user's policy meet a
  learning robot);
- an observation: the robot's raw, robot-centric perception (sensor range and field of view
  applied by the world exactly as for the robot processes) as a `Dict` of fixed-size arrays —
  "self" (v, w, gripper open / closed / holding as 0 / 1 / 2, lifted, bumper, holding an object),
  "objects" (one row per object of the scenario, by id: seen, x, y, z, yaw, width, height, mass,
  friction), "bases" (one row per base, in the scenario's order: seen, x, y, radius) and "robots"
  (one row per other robot, in the scenario's order: seen, x, y, z, yaw, LED, gripper code); a
  row that is not seen is all zeros. `infos[agent]["perception"]` is the `Perception` itself;
- an action: `Box(5)` = (forward, turn, grip, lift, LED): forward and turn in [-1, 1] are
  fractions of the robot's morphology (`motor_speed`, `turn_speed`, as the world applies every
  command), grip and lift close the gripper / raise the lift when >= 0.5, the LED is the value
  others see (the thesis' robots show their well-being; a user's policy chooses);
- the reward: what the robot's motivation layer (§4, its config's drive) gives it over the tick
  (Eq. 5.11's sum: transition rewards plus reward rates times the period), so the thesis'
  drives are the tasks;
- terminations: every agent when every robot has `episodes` deliveries (the world process'
  stop rule); truncations: every agent at `sim_seconds`;
- `reset(seed=...)`: the seed fans out to the world and every robot as in `swarm up --seed`;
  without one, the first reset uses the scenario's seed and later ones draw from it;
- `render()` (`render_mode="rgb_array"`): the top-down arena as an RGB array.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from swarm import config as cfgmod
from swarm.config import Scenario
from swarm.fleet.inproc import Lockstep
from swarm.motivation import build as build_motivation
from swarm.protocol import GRIPPER_STATES, Command, Perception

OBJECT_COLUMNS = ("seen", "x", "y", "z", "yaw", "width", "height", "mass", "friction")
BASE_COLUMNS = ("seen", "x", "y", "radius")
ROBOT_COLUMNS = ("seen", "x", "y", "z", "yaw", "led", "gripper")
SELF_COLUMNS = ("v", "w", "gripper", "lifted", "bumper", "holding")
ACTION_COLUMNS = ("forward", "turn", "grip", "lift", "led")
LED_LIMIT = 1e12
"""Bound of the LED values in the spaces (the thesis' well-being can reach -1e7)."""


def _row_bounds(columns: tuple[str, ...], reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Low and high of one row: positions within `reach`, angles within pi."""
    bounds = {"seen": (0.0, 1.0), "x": (-reach, reach), "y": (-reach, reach), "z": (-5.0, 5.0),
              "yaw": (-np.pi, np.pi), "width": (0.0, 100.0), "height": (0.0, 100.0),
              "mass": (0.0, 1e4), "friction": (0.0, 100.0), "radius": (0.0, 100.0),
              "led": (-LED_LIMIT, LED_LIMIT), "gripper": (0.0, 2.0), "v": (-100.0, 100.0),
              "w": (-100.0, 100.0), "lifted": (0.0, 1.0), "bumper": (0.0, 1.0),
              "holding": (0.0, 1.0)}
    lo, hi = zip(*(bounds[c] for c in columns))
    return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)


def _table(n: int, columns: tuple[str, ...], reach: float) -> spaces.Box:
    lo, hi = _row_bounds(columns, reach)
    return spaces.Box(np.tile(lo, (n, 1)), np.tile(hi, (n, 1)), dtype=np.float64)


class SwarmEnv(ParallelEnv):
    """PettingZoo `ParallelEnv` over a scenario (module docstring)."""

    metadata = {"name": "swarm_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, config: str | Path | Scenario, *, sim_seconds: float | None = 600.0,
                 episodes: int | None = None, thesis: list[str] | tuple[str, ...] = (),
                 render_mode: str | None = None, render_size: int = 480) -> None:
        sc = config if isinstance(config, Scenario) else cfgmod.load(Path(config))
        if sc.world.clock != "lockstep":
            sc = cfgmod.from_dict(cfgmod.merge(cfgmod.to_dict(sc), {"world": {"clock": "lockstep"}}))
        unknown = sorted(set(thesis) - set(sc.robot_ids))
        if unknown:
            raise ValueError(f"thesis: no robot {unknown[0]!r} in the scenario; robots: "
                             f"{', '.join(sc.robot_ids)}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: use None or 'rgb_array'")
        if sim_seconds is None and episodes is None:
            raise ValueError("give sim_seconds or episodes (the stop rule)")
        self.scenario = sc
        self.sim_seconds, self.episodes = sim_seconds, episodes
        self.thesis = tuple(thesis)
        self.render_mode, self.render_size = render_mode, render_size
        self.possible_agents = [r for r in sc.robot_ids if r not in self.thesis]
        self.agents: list[str] = []
        self._n_objects = sum(o.count for o in sc.world.objects)
        self._base_ids = [b.id for b in sc.world.bases]
        w, h = sc.world.arena.size
        self._reach = float(np.hypot(w, h)) + 1.0
        self.observation_spaces = {a: self._observation_space() for a in self.possible_agents}
        self.action_spaces = {a: spaces.Box(np.array([-1.0, -1.0, 0.0, 0.0, -LED_LIMIT]),
                                            np.array([1.0, 1.0, 1.0, 1.0, LED_LIMIT]),
                                            dtype=np.float64) for a in self.possible_agents}
        self._loop: Lockstep | None = None
        self._seeds = np.random.default_rng(sc.scenario.seed)
        self._first_reset = True
        self._percs: dict[str, Perception] = {}

    # -- spaces -------------------------------------------------------------------------------
    def _observation_space(self) -> spaces.Dict:
        others = len(self.scenario.robot_ids) - 1
        lo, hi = _row_bounds(SELF_COLUMNS, self._reach)
        return spaces.Dict({
            "self": spaces.Box(lo, hi, dtype=np.float64),
            "objects": _table(self._n_objects, OBJECT_COLUMNS, self._reach),
            "bases": _table(len(self._base_ids), BASE_COLUMNS, self._reach),
            "robots": _table(others, ROBOT_COLUMNS, self._reach),
        })

    def observation_space(self, agent: str) -> spaces.Dict:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    # -- episode ------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None:
            seed = self.scenario.scenario.seed if self._first_reset else int(
                self._seeds.integers(2**31))
        self._first_reset = False
        self.close()
        self.seed = int(seed)
        # the codec is lossless (tests/integration/test_inproc.py): no round trip here
        self._loop = Lockstep(self.scenario, self.seed, roundtrip=False,
                              external=set(self.possible_agents))
        values = {b.id: b.value for b in self.scenario.world.bases}
        self._motivation = {a: build_motivation(self.scenario.motivation, values)
                            for a in self.possible_agents}
        self.agents = list(self.possible_agents)
        self._percs = self._loop.perceive()
        for a in self.agents:  # the drives start from the first perception (no reward yet)
            self._motivation[a].perceive(self._percs[a], a)
        return ({a: self.observe(self._percs[a], a) for a in self.agents},
                {a: {"perception": self._percs[a]} for a in self.agents})

    def step(self, actions: dict[str, np.ndarray]):
        loop = self._loop
        if loop is None or not self.agents:
            raise RuntimeError("step() before reset(), or after the episode ended")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for agent {missing[0]!r}")
        tick = loop.sim.tick
        for rid, p in self._percs.items():
            if rid in loop.robots:  # the thesis' tower of its config
                loop.apply(rid, loop.robots[rid].step(p).command)
            else:
                loop.apply(rid, self.command(actions[rid], tick))
        loop.advance()
        period = loop.sim.control_period
        self._percs = loop.perceive()
        rewards = {}
        for a in self.agents:
            m = self._motivation[a].perceive(self._percs[a], a)
            rewards[a] = float(sum(m.r) + sum(m.rho) * period)
        done = self.episodes is not None and all(n >= self.episodes for n in loop.delivered.values())
        over = self.sim_seconds is not None and loop.sim.t >= self.sim_seconds - 1e-9
        obs = {a: self.observe(self._percs[a], a) for a in self.agents}
        infos = {a: {"perception": self._percs[a]} for a in self.agents}
        terminations = dict.fromkeys(self.agents, done)
        truncations = dict.fromkeys(self.agents, over and not done)
        if done or over:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array" or self._loop is None:
            return None
        return self._loop.sim.render_rgb(self.render_size)

    def close(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None

    # -- the conversions ----------------------------------------------------------------------
    @property
    def robots(self):
        """The `Robot` cores of the robots the thesis' tower runs (`thesis=`), by id."""
        return {} if self._loop is None else self._loop.robots

    @property
    def deliveries(self) -> dict[str, int]:
        """Deliveries per robot so far (the world's events)."""
        return {} if self._loop is None else dict(self._loop.delivered)

    def observe(self, p: Perception, agent: str) -> dict[str, np.ndarray]:
        """The observation of `agent` from its raw perception (module docstring)."""
        me = p.self_state
        own = np.array([me.v, me.w, GRIPPER_STATES.index(me.gripper), me.lifted, me.bumper,
                        me.holding >= 0], dtype=np.float64)
        objects = np.zeros((self._n_objects, len(OBJECT_COLUMNS)))
        for o in p.objects:
            if 0 <= o.id < self._n_objects:
                objects[o.id] = (1.0, o.x, o.y, o.z, o.yaw, o.width, o.height, o.mass, o.friction)
        bases = np.zeros((len(self._base_ids), len(BASE_COLUMNS)))
        index = {b: i for i, b in enumerate(self._base_ids)}
        for b in p.bases:
            bases[index[b.id]] = (1.0, b.x, b.y, b.radius)
        others = [r for r in self.scenario.robot_ids if r != agent]
        slot = {r: i for i, r in enumerate(others)}
        robots = np.zeros((len(others), len(ROBOT_COLUMNS)))
        for r in p.robots:
            if r.id in slot:
                robots[slot[r.id]] = (1.0, r.x, r.y, r.z, r.yaw,
                                      float(np.clip(r.led, -LED_LIMIT, LED_LIMIT)),
                                      GRIPPER_STATES.index(r.gripper))
        v, w = (float(np.clip(x, -100.0, 100.0)) for x in own[:2])
        own[:2] = (v, w)
        return {"self": own, "objects": objects, "bases": bases, "robots": robots}

    @staticmethod
    def command(action: np.ndarray, tick: int) -> Command:
        """The world's `Command` for one action (module docstring)."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (5,) or not np.all(np.isfinite(a)):
            raise ValueError(f"an action is 5 finite numbers {ACTION_COLUMNS}, got {action!r}")
        return Command(tick=tick, motor=(float(np.clip(a[0], -1, 1)), float(np.clip(a[1], -1, 1))),
                       grip=bool(a[2] >= 0.5), lift=bool(a[3] >= 0.5),
                       led=float(np.clip(a[4], -LED_LIMIT, LED_LIMIT)))

    @staticmethod
    def action(cmd: Command) -> np.ndarray:
        """The action that gives `cmd` (to drive the env with one of our controllers)."""
        return np.array([cmd.motor[0], cmd.motor[1], float(cmd.grip), float(cmd.lift),
                         float(np.clip(cmd.led, -LED_LIMIT, LED_LIMIT))])
