"""StrategyConfig: the §7.2 defaults, validation naming the key, plain-data round trip."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from swarm.errors import ConfigError
from swarm.strategy.config import StrategyConfig


def test_defaults_are_those_of_section_7_2():
    c = StrategyConfig()
    assert (c.theta_tv, c.theta_f, c.reward_window, c.theta_rv, c.theta_l) == (0.2, 0.01, 20, 0.01, 6)
    assert (c.deterministic_p, c.beta, c.horizon) == (0.8, 0.1, None)


def test_every_field_is_documented():
    text = inspect.getsource(StrategyConfig)
    for f in dataclasses.fields(StrategyConfig):
        after = text.split(f"\n    {f.name}:", 1)[1].splitlines()[1].strip()
        assert after.startswith('"""') and len(after) > 20, f.name


@pytest.mark.parametrize("key, value", [
    ("beta", 0.0), ("theta_f", 0.7), ("horizon", 1), ("horizon", 2.5), ("max_backups", 0),
    ("heuristics", ("failure", "magic")), ("heuristics", ("failure", "failure")),
    ("epsilon", float("nan")), ("theta_tv", "high"), ("observation_scale", (1.0, 0.0)),
])
def test_bad_values_name_the_key(key, value):
    with pytest.raises(ConfigError, match=f"strategy.{key}"):
        StrategyConfig(**{key: value})


def test_round_trip_and_unknown_keys():
    c = StrategyConfig(horizon=2000, observation_scale=(1.0, 3.14), heuristics=("transition",))
    assert StrategyConfig.from_dict(c.to_dict()) == c
    assert isinstance(c.to_dict()["heuristics"], list)
    with pytest.raises(ConfigError, match="strategy.gamma"):
        StrategyConfig.from_dict({"gamma": 0.9})
