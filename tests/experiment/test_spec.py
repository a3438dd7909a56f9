from __future__ import annotations

from pathlib import Path

import pytest

from swarm.errors import ConfigError
from swarm.experiment import spec

ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path, body: str) -> Path:
    p = tmp_path / "e.toml"
    p.write_text(f'[experiment]\nname = "e"\nscenario = "{ROOT / "configs/ctf3.toml"}"\n{body}')
    return p


def test_shipped_experiment_loads():
    e = spec.load(ROOT / "configs/experiments/ctf3-nearest-vs-best.toml")
    assert len(e.seeds) >= 10 and e.compare == ("best", "nearest")
    assert {r.target_base for r in e.condition("best").scenario.robots} == {"best"}
    assert {r.target_base for r in e.condition("nearest").scenario.robots} == {"nearest"}


def test_overrides_reach_every_list_entry_and_nested_tables(tmp_path):
    e = spec.load(write(tmp_path, 'seeds = [4, 9]\nsim_seconds = 5\n'
                        '[conditions.slow]\n"robots.*.morphology.motor_speed" = 0.05\n'
                        '"world.control_period" = 0.2\n'))
    sc = e.condition("slow").scenario
    assert e.seeds == (4, 9) and sc.world.control_period == 0.2
    assert {r.morphology.motor_speed for r in sc.robots} == {0.05}
    assert e.compare is None  # one condition: nothing to compare


@pytest.mark.parametrize("body, message", [
    ("sim_seconds = 5\n", "at least one [conditions.NAME]"),
    ('[conditions.a]\n"robots.*.target_base" = "best"\n', "exactly one stop rule"),
    ('sim_seconds = 5\nepisodes = 3\n[conditions.a]\nx = 1\n', "exactly one stop rule"),
    ('sim_seconds = 5\nuntil_explored = true\n[conditions.a]\nx = 1\n', "exactly one stop rule"),
    ('until_explored = "yes"\n[conditions.a]\nx = 1\n', "experiment.until_explored: expected true or false"),
    ('sim_seconds = 5\n[conditions.a]\n"robots.*.target_base" = "pink"\n',
     "conditions.a: robots.r1.target_base: 'pink' is not allowed"),
    ('sim_seconds = 5\n[conditions.a]\n"robots.*.wheels" = 3\n',
     "conditions.a: unknown key robots[0].wheels"),
    ('sim_seconds = 5\nseeds = 0\n[conditions.a]\n"world.respawn" = true\n',
     "experiment.seeds: 0 is not allowed"),
    ('sim_seconds = 5\nplots = ["pie"]\n[conditions.a]\n"world.respawn" = true\n',
     "experiment.plots: 'pie' is not allowed"),
    ('sim_seconds = 5\ncompare = ["a", "z"]\n[conditions.a]\n"world.respawn" = true\n'
     '[conditions.b]\n"world.respawn" = false\n', "must name two of the conditions a, b"),
    ('sim_seconds = 5\nspeed = 1\n[conditions.a]\n"world.respawn" = true\n',
     "unknown key experiment.speed"),
])
def test_bad_experiments_name_the_problem(tmp_path, body, message):
    with pytest.raises(ConfigError) as e:
        spec.load(write(tmp_path, body))
    assert message in str(e.value)


def test_with_seeds():
    e = spec.load(ROOT / "configs/experiments/ctf3-nearest-vs-best.toml").with_seeds(3)
    assert e.seeds == (1, 2, 3)


def test_the_chapter_9_explorations_stop_when_every_robot_has_tried_every_object():
    from swarm.experiment.runner import RunSpec, _up_argv

    for name in ("ch9_selection", "ch9_robustness", "ch9_clustering"):
        e = spec.load(ROOT / f"configs/experiments/{name}.toml")
        assert e.until_explored and e.sim_seconds is None and e.episodes is None, name
        argv = _up_argv(e, RunSpec("explore", 1, Path("r"), Path("s.toml")))
        assert argv[-3:] == ["--until-explored", "--sim-seconds", f"{e.max_sim_seconds}"], name
    assert len(spec.load(ROOT / "configs/experiments/ch9_robustness.toml").seeds) >= 10
    assert len(spec.load(ROOT / "configs/experiments/ch9_clustering.toml").seeds) >= 10
