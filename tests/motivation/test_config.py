from __future__ import annotations

import tomllib

import pytest

from swarm.errors import ConfigError
from swarm.motivation.config import MotivationConfig, build, from_table
from swarm.motivation.drives import CollectDeliverDrive, PushDrive

VALUES = {"red": 20.0, "yellow": 20.0, "black": 10000.0}


def test_defaults_are_the_section_8_6_1_drive():
    layer = build(MotivationConfig(), VALUES)
    (drive,) = layer.drives
    assert isinstance(drive, CollectDeliverDrive)
    assert drive.collect_reward == 10.0 and dict(drive.base_values) == VALUES
    assert drive.excitation == 0.1 and layer.threshold_reward == 1.0


def test_push_drive_uses_the_only_base_by_default():
    layer = build(MotivationConfig(drive="push"), {"yellow": 100.0})
    (drive,) = layer.drives
    assert isinstance(drive, PushDrive) and drive.goal_base == "yellow"
    assert drive.excitation == 0.0 and drive.initial == 0.0  # Eq. 7.2 exactly


def test_fields_reach_the_drive_and_the_layer():
    cfg = MotivationConfig(drive="collect_deliver", collect_reward=0, threshold_reward=2,
                           threshold=5, priority=3, excitation=0.0, initial=1e6)
    layer = build(cfg, VALUES)
    (drive,) = layer.drives
    assert (drive.collect_reward, drive.threshold, drive.priority, drive.excitation,
            drive.initial) == (0.0, 5.0, 3.0, 0.0, 1e6)
    assert layer.threshold_reward == 2.0
    assert isinstance(cfg.collect_reward, float)  # ints from TOML become floats


def test_from_a_toml_table():
    table = tomllib.loads('[motivation]\ndrive = "push"\ngoal_base = "red"\n')["motivation"]
    assert from_table(table) == MotivationConfig(drive="push", goal_base="red")
    assert build(from_table(table), VALUES).drives[0].goal_base == "red"


@pytest.mark.parametrize("kwargs, message", [
    ({"drive": "pull"}, "motivation.drive: 'pull' is not allowed; use one of 'push' | 'collect_deliver'"),
    ({"threshold_reward": 0.0}, "motivation.threshold_reward: 0.0 is out of range; allowed > 0"),
    ({"collect_reward": -10.0}, "motivation.collect_reward: -10.0 is out of range; allowed >= 0"),
    ({"priority": -1.0}, "motivation.priority: -1.0 is out of range; allowed > 0"),
    ({"threshold": -0.5}, "motivation.threshold: -0.5 is out of range; allowed >= 0"),
    ({"excitation": -0.1}, "motivation.excitation: -0.1 is out of range; allowed >= 0"),
    ({"initial": "lots"}, "motivation.initial: expected a number, got 'lots'"),
    ({"approach_gain": float("nan")}, "motivation.approach_gain: expected a finite number, got nan"),
    ({"collect_reward": True}, "motivation.collect_reward: expected a number, got True"),
    ({"goal_base": ""}, "motivation.goal_base: '' is not allowed; give a base id from world.bases"),
])
def test_bad_values_name_the_key_the_value_and_what_is_allowed(kwargs, message):
    with pytest.raises(ConfigError) as e:
        MotivationConfig(**kwargs)
    assert str(e.value) == message


def test_unknown_key_in_the_table_is_an_error():
    with pytest.raises(ConfigError, match="unknown key motivation.colect_reward; allowed keys here: "
                                          "approach_gain, collect_reward"):
        from_table({"colect_reward": 10})


@pytest.mark.parametrize("goal, bases, message", [
    ("blue", VALUES, "motivation.goal_base: 'blue' is not allowed; use one of 'red' | 'yellow' | 'black'"),
    (None, VALUES, "motivation.goal_base: missing; the push drive needs one of 'red' | 'yellow' | 'black'"),
    (None, {}, "motivation.goal_base: the push drive needs a goal base and the scenario has no world.bases"),
])
def test_push_goal_base_must_be_a_scenario_base(goal, bases, message):
    with pytest.raises(ConfigError) as e:
        build(MotivationConfig(drive="push", goal_base=goal), bases)
    assert str(e.value) == message


def test_non_finite_base_value_is_an_error():
    with pytest.raises(ConfigError, match="world.bases.red.value: expected a finite number"):
        build(MotivationConfig(), {"red": float("inf")})
