"""The arena as a PettingZoo environment (swarm/env.py): PettingZoo's own API and seed tests on
ctf1, ctf3 and a mixed-morphology field, and a scripted episode through the env that delivers what
the same seed delivers under `swarm up` (real PyBullet, and a real fleet for the comparison)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from swarm import config as cfgmod
from swarm.env import SwarmEnv
from swarm.robot.core import Robot
from tests.integration.conftest import CONFIGS, events, swarm

FIELDS = ["ctf1.toml", "ctf3.toml", "ctf3_mixed.toml"]


@pytest.mark.parametrize("name", FIELDS)
def test_pettingzoo_api_and_seed_tests_pass(name):
    parallel_api_test(SwarmEnv(CONFIGS / name, sim_seconds=4.0), num_cycles=60)
    parallel_seed_test(functools.partial(SwarmEnv, CONFIGS / name, sim_seconds=3.0), num_cycles=40)


def test_observations_are_the_robots_perceptions_within_their_sensors():
    env = SwarmEnv(CONFIGS / "ctf3.toml", sim_seconds=2.0)
    obs, infos = env.reset(seed=5)
    for agent in env.agents:
        p, o = infos[agent]["perception"], obs[agent]
        assert env.observation_space(agent).contains(o)
        seen = {int(i) for i in np.flatnonzero(o["objects"][:, 0])}
        assert seen == {q.id for q in p.objects}
        for q in p.objects:
            assert o["objects"][q.id, 1:3] == pytest.approx([q.x, q.y])
            assert np.hypot(q.x, q.y) <= env.scenario.robot(agent).sensor.range + 1e-9
        assert o["robots"][:, 0].sum() == len(p.robots)
    env.close()


def test_a_scripted_episode_through_the_env_delivers_what_swarm_up_delivers(tmp_path):
    """Each agent driven by the robot core of its config (scripted skills, its seed's generator)
    through the env's observations and actions: the world's deliveries are those of a real fleet
    with the same seed, tick for tick."""
    sc = cfgmod.load(CONFIGS / "ctf3.toml")
    seed, seconds = 3, 150.0
    env = SwarmEnv(sc, sim_seconds=seconds)
    obs, infos = env.reset(seed=seed)
    cores = {a: Robot(sc, a, seed) for a in env.agents}
    total = dict.fromkeys(env.agents, 0.0)
    while env.agents:
        actions = {a: env.action(cores[a].step(infos[a]["perception"]).command) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for a, r in rewards.items():
            total[a] += r
    got = env.deliveries
    assert sum(got.values()) > 0 and all(truncs.values())
    run = tmp_path / "fleet"
    out = swarm("up", str(CONFIGS / "ctf3.toml"), "--seed", str(seed), "--sim-seconds", str(seconds),
                "--run-dir", str(run), "--quiet")
    assert out.returncode == 0, out.stderr[-2000:]
    fleet = {a: 0 for a in got}
    for e in events(run):
        if e["kind"] == "delivered":
            fleet[e["robot"]] += 1
    assert got == fleet
    # the reward is the motivation layer's: the robot cores' own sums, which end at the tick
    # before the last (the env's last reward is for the tick no core stepped on)
    for a, core in cores.items():
        assert total[a] - rewards[a] == pytest.approx(core.reward, rel=1e-9, abs=1e-9)
    env.close()


def test_a_users_policy_beside_a_learning_robot_of_the_thesis():
    data = cfgmod.to_dict(cfgmod.load(CONFIGS / "ctf3.toml"))
    data["robots"] = [{"id": "me"}, {"id": "b", "controller": "learning", "skills": "scripted"}]
    env = SwarmEnv(cfgmod.from_dict(data), sim_seconds=60.0, thesis=["b"])
    env.reset(seed=2)
    assert env.agents == ["me"] and list(env.robots) == ["b"]
    while env.agents:
        env.step({"me": np.array([0.5, 0.2, 0.0, 0.0, 0.0])})
    assert env.robots["b"].controller.name == "learning"
    assert env.robots["b"].controller.strategies[0].status()["experience"] > 1
    env.close()


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="no robot 'x9'"):
        SwarmEnv(CONFIGS / "ctf3.toml", thesis=["x9"])
    env = SwarmEnv(CONFIGS / "ctf1.toml", sim_seconds=1.0)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="5 finite numbers"):
        env.step({"r1": np.array([0.1, 0.2])})
    with pytest.raises(ValueError, match="no action for agent 'r1'"):
        env.step({})
    env.close()
