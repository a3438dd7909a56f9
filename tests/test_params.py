"""swarm.params, the one config schema (issue 22): every table is declared with `param`, checked by
the same code wherever it sits, named by where it sits, and a part's parameters are derived from
its parent's with one declaration per bound."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest

from swarm import config, params
from swarm.errors import ConfigError
from swarm.params import Invalid, Params, param

CONFIGS = Path(__file__).parent.parent / "configs"


@dataclasses.dataclass(frozen=True)
class Part(Params, key="part"):
    n: int = param(2, lo=1, hi=9)
    x: float = param(1.0, gt=0.0)
    names: tuple[str, ...] = param(("a",), choices=("a", "b"))
    at: tuple[float, float] | None = param(None)

    def check(self) -> None:
        if self.n == 3 and self.x == 3.0:
            raise Invalid("x", "3.0 is not allowed with n = 3")


@dataclasses.dataclass(frozen=True)
class Whole(Params, key="whole"):
    parts: tuple[Part, ...] = param(())
    part: Part = param(factory=Part)


@pytest.mark.parametrize("table, message", [
    ({"parts": [{}, {"n": 0}]}, "parts[1].n: 0 is out of range; allowed [1, 9]"),
    ({"part": {"x": 0}}, "part.x: 0.0 is out of range; allowed > 0"),
    ({"part": {"names": ["a", "c"]}}, "part.names: 'c' is not allowed; use one of 'a' | 'b'"),
    ({"part": {"names": ["a", 1]}}, "part.names[1]: expected a string, got 1"),
    ({"part": {"at": [1.0]}}, "part.at: expected 2 values, got 1: [1.0]"),
    ({"part": {"n": 2.5}}, "part.n: expected an integer, got 2.5"),
    ({"part": {"x": float("inf")}}, "part.x: expected a finite number, got inf"),
    ({"part": {"m": 1}}, "unknown key part.m; allowed keys here: at, n, names, x"),
    ({"part": {"n": 3, "x": 3}}, "part.x: 3.0 is not allowed with n = 3"),  # a check(), located
    ({"parts": [{"n": 3, "x": 3}]}, "parts[0].x: 3.0 is not allowed with n = 3"),
])
def test_a_table_is_named_by_where_it_sits(table, message):
    with pytest.raises(ConfigError) as e:
        params.build(Whole, table, "")
    assert str(e.value) == message


def test_made_in_code_it_is_named_by_its_key_and_converted():
    with pytest.raises(ConfigError, match=r"^part\.x: 3\.0 is not allowed with n = 3$"):
        Part(n=3, x=3)
    p = Part(x=2, names=["b"], at=[1, 2])  # type: ignore[arg-type]
    assert p.x == 2.0 and isinstance(p.x, float) and p.names == ("b",) and p.at == (1.0, 2.0)
    assert Part.from_dict(p.to_dict()) == p and p.to_dict()["names"] == ["b"]
    with pytest.raises(ConfigError, match="unknown key part.y"):
        Part.from_dict({"y": 1})


def test_the_prefix_of_a_layer_check_is_where_its_table_sits():
    robot = {"id": "r1", "controller": "learning"}
    cases = [({"strategy": {"heuristics": ["reward", "reward"]}},
              "robots[0].strategy.heuristics: ['reward', 'reward'] names one twice"),
             ({"skill": {"reliable_after": 5, "max_attempts": 4}},
              "robots[0].skill.max_attempts: 4 is below reliable_after 5"),
             ({"skill": {"kinds": []}}, "robots[0].skill.kinds: empty"),
             ({"skill": {"max_centers": 5}},
              "robots[0].skill.max_centers: 5 is out of range; allowed [10, 5000]")]
    for extra, message in cases:
        with pytest.raises(ConfigError) as e:
            config.from_dict({"robots": [{**robot, **extra}]})
        assert str(e.value).startswith(f"<dict>: {message}"), str(e.value)
    from swarm.strategy.config import StrategyConfig

    with pytest.raises(ConfigError, match=r"^strategy\.heuristics: "):
        StrategyConfig(heuristics=("reward", "reward"))


def test_the_skill_layers_parts_are_derived_from_its_config_with_one_bound_each():
    from swarm.skill.config import SkillConfig
    from swarm.skill.layer import SkillLayer
    from swarm.skill.manager import ManagerParams
    from swarm.skill.minimizer import MinimizerParams
    from swarm.skill.models import ModelParams

    c = SkillConfig(max_errors=1, interest_window=7, max_centers=40, grid=5, cobyla_maxiter=0,
                    kinds=("poly",), features=("angle", "distance", "height"))
    layer = SkillLayer(c, n_actuators=3)
    parts = (layer.manager.params, layer.models.params, layer.minimizer.params)
    assert parts == (ManagerParams.from_config(c), ModelParams.from_config(c),
                     MinimizerParams.from_config(c, 3))
    for part in parts:
        shared = [f for f in dataclasses.fields(part) if f.name in SkillConfig.__dataclass_fields__]
        assert shared
        for f in shared:
            assert getattr(part, f.name) == getattr(c, f.name), f.name
            assert f.metadata == SkillConfig.__dataclass_fields__[f.name].metadata, f.name
            assert f.default == SkillConfig.__dataclass_fields__[f.name].default, f.name
    assert layer.minimizer.params.bounds == ((-1.0, 1.0),) * 3


def test_the_experiment_table_is_declared_too(tmp_path):
    from swarm.experiment import spec

    p = tmp_path / "e.toml"
    p.write_text(f'[experiment]\nname = "e"\nscenario = "{CONFIGS / "ctf1.toml"}"\nepisodes = 0\n'
                 '[conditions.a]\n"world.respawn" = true\n')
    with pytest.raises(ConfigError, match=r"experiment\.episodes: 0 is out of range; allowed >= 1"):
        spec.load(p)
    assert {f.name for f in dataclasses.fields(spec.ExperimentTable)} >= {"seeds", "engine", "plots"}


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.toml")), ids=lambda p: p.name)
def test_the_resolved_config_is_toml_that_loads_back_to_the_same(tmp_path, path):
    sc = config.load(path)
    resolved = config.merge(config.to_dict(sc), {"scenario": {"seed": 7}})
    text = config.dumps_toml(resolved)
    assert tomllib.loads(text) == resolved
    out = tmp_path / "config.toml"
    out.write_text(text)
    assert config.load(out) == dataclasses.replace(
        sc, scenario=dataclasses.replace(sc.scenario, seed=7))
