from __future__ import annotations

from pathlib import Path

import pytest

from swarm import config
from swarm.errors import ConfigError

CONFIGS = Path(__file__).parent.parent / "configs"


def minimal(**robot) -> dict:
    return {"world": {"bases": [{"id": "y", "position": [1.0, 1.0]}]},
            "robots": [{"id": "r1", **robot}]}


@pytest.mark.parametrize("name", ["ctf1", "ctf3", "ctf5"])
def test_shipped_configs_load(name):
    sc = config.load(CONFIGS / f"{name}.toml")
    assert sc.robots and sc.world.bases


def test_ctf3_values_follow_thesis():
    sc = config.load(CONFIGS / "ctf3.toml")
    assert {b.id: b.value for b in sc.world.bases} == {"red": 20, "yellow": 20, "black": 10000}


def test_groups_expand():
    sc = config.from_dict({"robots": [{"id": "r", "count": 3}, {"id": "x"}]})
    assert sc.robot_ids == ("r1", "r2", "r3", "x")


def test_defaults_follow_thesis():
    sc = config.from_dict(minimal())
    assert sc.world.physics_hz == 120 and sc.world.control_period == 0.1
    m = sc.robots[0].morphology
    assert 0.03 <= m.motor_speed <= 0.2 and 0.3 <= m.motor_power <= 6.0  # Tab. 9.2


@pytest.mark.parametrize("data, message", [
    ({"robots": [{"id": "r1", "speed": 1}]}, "unknown key robots[0].speed; allowed keys here:"),
    ({"robots": [{"id": "r1"}], "wrld": {}}, "unknown key wrld"),
    ({"robots": [{"id": "r1", "controller": "magic"}]},
     "robots[0].controller: 'magic' is not allowed; use one of 'scripted'"),
    ({"robots": [{"id": "r1", "morphology": {"motor_power": 0}}]},
     "robots[0].morphology.motor_power: 0.0 is out of range"),
    ({"robots": [{"id": "r1"}], "world": {"clock": "fast"}},
     "world.clock: 'fast' is not allowed; use one of 'lockstep' | 'realtime'"),
    ({"robots": [{"id": "r1"}], "world": {"physics_hz": "fast"}},
     "world.physics_hz: expected a number"),
    ({"robots": [{"id": "r1", "position": [1.0]}]}, "robots[0].position: expected 2 values"),
    ({"robots": [{"id": "r1"}, {"id": "r1"}]}, "duplicate id 'r1'"),
    ({"robots": [{"id": "r 1"}]}, "robots.id: 'r 1' is not allowed"),
    ({"robots": []}, "at least one [[robots]]"),
    ({"robots": [{"id": "r1", "target_base": "pink"}]}, "target_base: 'pink' is not allowed"),
    ({"robots": [{"id": "r1"}], "world": {"bases": [{"id": "b", "position": [9.0, 0.0]}]}},
     "outside the arena"),
    ({"robots": [{"id": "r1", "region": [[-1.0, 2.0], [1.0, 9.0]]}]},
     "robots.r1.region: ((-1.0, 2.0), (1.0, 9.0)) is outside the arena"),
    ({"robots": [{"id": "r1", "region": [[1.0, 2.0], [-1.0, 3.0]]}]},
     "robots.r1.region: ((1.0, 2.0), (-1.0, 3.0)) needs x0 < x1"),
    ({"robots": [{"id": "r1"}], "world": {"bases": [{"position": [0.0, 0.0]}]}},
     "missing required key world.bases[0].id"),
])
def test_bad_values_name_the_key(data, message):
    with pytest.raises(ConfigError) as e:
        config.from_dict(data)
    assert message in str(e.value)


def test_unknown_robot_id():
    sc = config.from_dict(minimal())
    with pytest.raises(ConfigError, match="unknown robot id 'r9'; this scenario has: r1"):
        sc.robot("r9")


def test_resolved_config_round_trips(tmp_path):
    sc = config.load(CONFIGS / "ctf3.toml")
    path = tmp_path / "resolved.toml"
    path.write_text(config.dumps_toml(config.to_dict(sc)))
    again = config.load(path)
    assert again == sc


def test_bad_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[world\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        config.load(bad)
    with pytest.raises(ConfigError, match="config file not found"):
        config.load(tmp_path / "nope.toml")


@pytest.mark.parametrize("data, message", [
    ({"robots": [{"id": "r1", "morphology": {"chassis": [0.0, 0.0, 0.0]}}]},
     "chassis: length 0.0 is out of range"),
    ({"robots": [{"id": "r1", "morphology": {"chassis": [0.4, 0.1, 0.2]}}]},
     "chassis: width 0.1 is out of range"),
    ({"robots": [{"id": "r1"}], "world": {"bases": [{"id": "b", "position": [0.0, 0.0],
                                                    "colour": [2.0, 0.0, 0.0]}]}},
     "colour: (2.0, 0.0, 0.0) is out of range"),
    ({"robots": [{"id": "r1"}], "world": {"objects": [{"position": [9.0, 0.0]}]}},
     "world.objects[0].position: (9.0, 0.0) is outside the arena"),
    ({"robots": [{"id": "r1", "position": [3.99, 0.0]}]}, "robots.r1.position"),
])
def test_geometry_is_checked(data, message):
    with pytest.raises(ConfigError) as e:
        config.from_dict(data)
    assert message in str(e.value)


def test_strings_survive_the_resolved_config(tmp_path):
    sc = config.from_dict({"scenario": {"name": 'two\nlines "quoted" \\ tab\t'},
                           "robots": [{"id": "r1"}]})
    path = tmp_path / "r.toml"
    path.write_text(config.dumps_toml(config.to_dict(sc)))
    assert config.load(path) == sc


@pytest.mark.parametrize("robot, key", [
    ('controller = "scripted"\nimitation = true', "robots.r1.imitation"),
    ('controller = "observer"\nskills = "learned"', "robots.r1.skills"),
    ('controller = "explorer"\nimitation = true', "robots.r1.imitation"),
    ('controller = "learning"\ndemonstrator = "affordance"', "robots.r1.demonstrator"),
    ('controller = "learning"\nimitation = true\ndemonstrator = "best"',
     "demonstrator: 'best' is not allowed"),
    ('controller = "learning"\nimitation = true\naffordance.eta = 2.0', "affordance.eta"),
])
def test_imitation_settings_that_cannot_work_fail_at_start(tmp_path, robot, key):
    from swarm.config import load

    text = (Path(__file__).parent.parent / "configs" / "ctf1.toml").read_text()
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text.replace('controller = "scripted"', robot))
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load(cfg)
