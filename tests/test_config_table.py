"""Bad configs, table-driven over every validated field (issue 8): a wrong type, a value out of
range and an unknown key in every section each fail at load with one line naming the key; so do
missing files. The table is generated from the config dataclasses' own metadata, so a field added
later is covered without editing this file."""

from __future__ import annotations

import copy
import dataclasses
import typing

import pytest

from swarm import config
from swarm.errors import ConfigError

BASE = {"robots": [{"id": "r1", "controller": "learning"}],
        "world": {"bases": [{"id": "b", "position": [1.0, 1.0]}], "objects": [{"position": [-1.0, -1.0]}]},
        "motivation": {"drive": "collect_deliver"}, "scenario": {"name": "t"}}

# TOML path of each section -> its dataclass
SECTIONS = {
    "scenario": config.ScenarioMeta, "world": config.WorldConfig, "world.arena": config.ArenaConfig,
    "world.bases[0]": config.BaseConfig, "world.objects[0]": config.ObjectConfig,
    "robots[0]": config.RobotConfig, "robots[0].morphology": config.MorphologyConfig,
    "robots[0].sensor": config.SensorConfig, "motivation": config.MotivationConfig,
    "bus": config.BusConfig, "bus.security": config.SecurityConfig,
}
for name in ("strategy", "skill", "imitator", "affordance"):
    SECTIONS[f"robots[0].{name}"] = typing.get_type_hints(config.RobotConfig)[name]


def _set(data: dict, path: str, key: str, value) -> dict:
    out = copy.deepcopy(data)
    node = out
    for part in path.split("."):
        if part.endswith("]"):
            name, i = part[:-1].split("[")
            node = node[name][int(i)]
        else:
            node = node.setdefault(part, {})
    node[key] = value
    return out


def _cases():
    for path, cls in SECTIONS.items():
        yield pytest.param(path, "no_such_key", 1, id=f"{path}.no_such_key-unknown")
        for f in dataclasses.fields(cls):
            hints = typing.get_type_hints(cls)
            if dataclasses.is_dataclass(hints[f.name]) or f.name == "zenoh_config":
                continue
            yield pytest.param(path, f.name, {"not": "a value"}, id=f"{path}.{f.name}-type")
            lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
            if lo is not None:
                yield pytest.param(path, f.name, lo - 1e6, id=f"{path}.{f.name}-below")
            if hi is not None:
                yield pytest.param(path, f.name, hi * 10 + 1e6, id=f"{path}.{f.name}-above")
            if f.metadata.get("choices") and all(isinstance(c, str) for c in f.metadata["choices"]):
                yield pytest.param(path, f.name, "no-such-choice", id=f"{path}.{f.name}-choice")


@pytest.mark.parametrize("path, key, value", list(_cases()))
def test_every_bad_value_fails_in_one_line_naming_the_key(path, key, value):
    with pytest.raises(ConfigError) as e:
        config.from_dict(_set(BASE, path, key, value))
    msg = str(e.value)
    assert "\n" not in msg, msg
    assert key in msg, f"{msg!r} does not name {key!r}"


def test_missing_files_fail_in_one_line(tmp_path):
    with pytest.raises(ConfigError, match="config file not found") as e:
        config.load(tmp_path / "nope.toml")
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError) as e:
        config.from_dict(_set(BASE, "bus", "zenoh_config", str(tmp_path / "zenoh.json5")))
    assert "zenoh_config" in str(e.value) and "\n" not in str(e.value)
