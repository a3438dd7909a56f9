"""Experiment files (`configs/experiments/*.toml`): a scenario, named conditions, seeds, a stop rule.

```toml
[experiment]
name = "ctf3-nearest-vs-best"
scenario = "../ctf3.toml"          # relative to this file
seeds = 10                         # a count (seeds 1..N) or a list [3, 5, 8]
sim_seconds = 600.0                # stop rule: simulated seconds per run ...
# episodes = 10                    # ... or deliveries per robot (capped by max_sim_seconds)
# until_explored = true            # ... or every explorer has tried every object it can reach
#                                  # (§9.7.2; capped by max_sim_seconds)
# engine = "inproc"                # how each run runs: "inproc" (default; one process, the
#                                  # fleet's run bit for bit) or "fleet" (real processes, a bus)
compare = ["best", "nearest"]      # the pair of conditions the report tests (a - b)
metrics = ["time", "reward_rate", "base_share", "homogeneity", "failures"]
plots = ["time", "reward_rate", "base_share", "homogeneity"]

[conditions.nearest]               # overrides of the scenario, as dotted paths;
"robots.*.target_base" = "nearest" # "*" applies to every entry of a list

[thesis.base_share]                # optional: what the thesis reports for a metric
figure = "Figs. 8.14, 8.15"
text = "..."
```

Every condition's scenario is built and validated when the experiment is loaded, so a bad
override fails at start naming the condition, the key and what is allowed.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarm import config as cfgmod
from swarm.errors import ConfigError

METRICS = ("time", "reward_rate", "base_share", "homogeneity", "failures", "experience",
           "regions", "imitated")
"""Metrics an experiment can ask for."""
PLOTS = ("time", "reward_rate", "base_share", "homogeneity", "failures", "experience", "regions",
         "imitated", "skill_map", "models")
"""Plots an experiment can ask for."""
_EXPERIMENT_KEYS = {"name", "scenario", "seeds", "sim_seconds", "episodes", "until_explored",
                    "max_sim_seconds", "compare", "metrics", "plots", "description",
                    "max_episode_index", "engine"}


@dataclass(frozen=True)
class Condition:
    """A named set of overrides and the scenario they give."""

    name: str
    overrides: dict[str, Any]
    scenario: cfgmod.Scenario
    raw: dict
    """The scenario as plain TOML data (written into the experiment's directory)."""


@dataclass(frozen=True)
class Experiment:
    """A whole experiment file, validated."""

    name: str
    path: Path
    scenario_path: Path
    seeds: tuple[int, ...]
    conditions: tuple[Condition, ...]
    sim_seconds: float | None
    """Stop after this many simulated seconds (or None with `episodes`)."""
    episodes: int | None
    """Stop when every robot has delivered this many times."""
    max_sim_seconds: float
    """Cap of a run with the `episodes` or the `until_explored` rule."""
    compare: tuple[str, str] | None
    metrics: tuple[str, ...]
    plots: tuple[str, ...]
    thesis: dict[str, dict[str, str]]
    description: str = ""
    max_episode_index: int | None = None
    """Last episode index shown in plots (default: the last one most seeds reached)."""
    until_explored: bool = False
    """Stop when every robot's command says done: each explorer has tried every object it can
    reach (§9.7.2: "the exploration phase stops after each robot has investigated each object";
    swarm/robot/explorer.py)."""
    engine: str = "inproc"
    """How a run is executed: "inproc" (one process, the fleet's lockstep run with the same
    events and knowledge: tests/integration/test_inproc.py) or "fleet" (`swarm up`'s processes)."""

    def condition(self, name: str) -> Condition:
        for c in self.conditions:
            if c.name == name:
                return c
        raise ConfigError(f"unknown condition {name!r}; this experiment has: "
                          f"{', '.join(c.name for c in self.conditions)}")

    def with_seeds(self, n: int) -> Experiment:
        """The experiment with seeds 1..n instead."""
        from dataclasses import replace

        if n < 1:
            raise ConfigError(f"--seeds: {n} is out of range; use a positive count")
        return replace(self, seeds=tuple(range(1, n + 1)))


def apply_override(data: dict, dotted: str, value: Any, where: str) -> None:
    """Set `value` at the dotted path in the raw scenario data; "*" spans list entries."""
    parts = dotted.split(".")

    def walk(node: Any, i: int, trail: str) -> None:
        key = parts[i]
        last = i == len(parts) - 1
        if key == "*":
            if not isinstance(node, list):
                raise ConfigError(f"{where}: {trail or 'top'} is not a list, '*' needs one")
            for item in node:
                if last:
                    raise ConfigError(f"{where}: {dotted!r} cannot end with '*'")
                walk(item, i + 1, f"{trail}.*")
            return
        if not isinstance(node, dict):
            raise ConfigError(f"{where}: {trail} is not a table")
        if last:
            node[key] = copy.deepcopy(value)
        else:
            nxt = node.get(key)
            if nxt is None:
                nxt = node[key] = {}
            walk(nxt, i + 1, f"{trail}.{key}" if trail else key)

    walk(data, 0, "")


def _seeds(v: Any, where: str) -> tuple[int, ...]:
    if isinstance(v, int) and not isinstance(v, bool) and v >= 1:
        return tuple(range(1, v + 1))
    if isinstance(v, list) and v and all(isinstance(s, int) and s >= 0 for s in v):
        if len(set(v)) != len(v):
            raise ConfigError(f"{where}: experiment.seeds has duplicates: {v!r}")
        return tuple(v)
    raise ConfigError(f"{where}: experiment.seeds: {v!r} is not allowed; use a positive count "
                      "or a list of non-negative integers")


def _names(v: Any, allowed: tuple[str, ...], key: str, where: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ConfigError(f"{where}: experiment.{key}: expected a list of names")
    for x in v:
        if x not in allowed:
            raise ConfigError(f"{where}: experiment.{key}: {x!r} is not allowed; "
                              f"use any of {', '.join(allowed)}")
    return tuple(v)


def load(path: str | Path) -> Experiment:
    """Load and validate an experiment file (and every condition's scenario)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError(f"experiment file not found: {p}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML: {e}") from None
    where = str(p)
    unknown = set(data) - {"experiment", "conditions", "thesis"}
    if unknown:
        raise ConfigError(f"{where}: unknown table {sorted(unknown)[0]!r}; "
                          "allowed: experiment, conditions, thesis")
    ex = data.get("experiment")
    if not isinstance(ex, dict):
        raise ConfigError(f"{where}: missing [experiment] table")
    bad = set(ex) - _EXPERIMENT_KEYS
    if bad:
        raise ConfigError(f"{where}: unknown key experiment.{sorted(bad)[0]}; allowed keys here: "
                          f"{', '.join(sorted(_EXPERIMENT_KEYS))}")
    for key in ("name", "scenario"):
        if not isinstance(ex.get(key), str):
            raise ConfigError(f"{where}: experiment.{key} is required (a string)")
    scen_path = (p.parent / ex["scenario"]).resolve()
    try:
        base = tomllib.loads(scen_path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{where}: experiment.scenario: file not found: {scen_path}") from None
    sim_seconds, episodes = ex.get("sim_seconds"), ex.get("episodes")
    until_explored = ex.get("until_explored", False)
    if not isinstance(until_explored, bool):
        raise ConfigError(f"{where}: experiment.until_explored: expected true or false, got "
                          f"{until_explored!r}")
    if (sim_seconds is not None) + (episodes is not None) + until_explored != 1:
        raise ConfigError(f"{where}: give exactly one stop rule: experiment.sim_seconds, "
                          "experiment.episodes or experiment.until_explored = true")
    if sim_seconds is not None and not (isinstance(sim_seconds, int | float) and sim_seconds > 0):
        raise ConfigError(f"{where}: experiment.sim_seconds: {sim_seconds!r} is out of range; "
                          "use a positive number")
    if episodes is not None and not (isinstance(episodes, int) and episodes >= 1):
        raise ConfigError(f"{where}: experiment.episodes: {episodes!r} is out of range; "
                          "use a positive integer")
    max_sim = ex.get("max_sim_seconds", 3600.0)
    if not (isinstance(max_sim, int | float) and max_sim > 0):
        raise ConfigError(f"{where}: experiment.max_sim_seconds: {max_sim!r} is out of range")
    conds_raw = data.get("conditions")
    if not isinstance(conds_raw, dict) or not conds_raw:
        raise ConfigError(f"{where}: at least one [conditions.NAME] table is required")
    conditions = []
    for name, overrides in conds_raw.items():
        if not isinstance(overrides, dict):
            raise ConfigError(f"{where}: conditions.{name} must be a table of overrides")
        raw = copy.deepcopy(base)
        here = f"{where}: conditions.{name}"
        for dotted, value in _flatten(overrides):
            apply_override(raw, dotted, value, here)
        try:
            sc = cfgmod.from_dict(raw, f"{here}")
        except ConfigError as e:
            raise ConfigError(str(e)) from None
        conditions.append(Condition(name, dict(_flatten(overrides)), sc, raw))
    names = [c.name for c in conditions]
    compare = ex.get("compare", names[:2] if len(names) >= 2 else None)
    if compare is not None:
        if (not isinstance(compare, list) or len(compare) != 2
                or any(c not in names for c in compare)):
            raise ConfigError(f"{where}: experiment.compare: {compare!r} must name two of the "
                              f"conditions {', '.join(names)}")
        compare = (compare[0], compare[1])
    thesis = data.get("thesis", {})
    if not isinstance(thesis, dict) or any(
            k not in METRICS + PLOTS or not isinstance(v, dict) for k, v in thesis.items()):
        raise ConfigError(f"{where}: [thesis.METRIC] tables must name a metric or plot of "
                          f"{', '.join(dict.fromkeys(METRICS + PLOTS))}")
    max_idx = ex.get("max_episode_index")
    engine = ex.get("engine", "inproc")
    if engine not in ("inproc", "fleet"):
        raise ConfigError(f"{where}: experiment.engine: {engine!r} is not allowed; use 'inproc' or "
                          "'fleet'")
    if engine == "inproc":
        realtime = [c.name for c in conditions if c.scenario.world.clock != "lockstep"]
        if realtime:
            raise ConfigError(f"{where}: experiment.engine = 'inproc' runs lockstep only; condition "
                              f"{realtime[0]!r} has another world.clock (use engine = 'fleet')")
    return Experiment(
        name=ex["name"], path=p.resolve(), scenario_path=scen_path, seeds=_seeds(
            ex.get("seeds", 10), where), conditions=tuple(conditions),
        sim_seconds=float(sim_seconds) if sim_seconds is not None else None,
        episodes=episodes, until_explored=until_explored, max_sim_seconds=float(max_sim),
        compare=compare,
        metrics=_names(ex.get("metrics", list(METRICS[:5])), METRICS, "metrics", where),
        plots=_names(ex.get("plots", list(PLOTS[:4])), PLOTS, "plots", where),
        thesis={k: {kk: str(vv) for kk, vv in v.items()} for k, v in thesis.items()},
        description=str(ex.get("description", "")),
        max_episode_index=int(max_idx) if max_idx is not None else None, engine=engine)


def _flatten(table: dict, prefix: str = "") -> list[tuple[str, Any]]:
    """Dotted-path pairs of a (possibly nested) overrides table."""
    out = []
    for k, v in table.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out.extend(_flatten(v, key))
        else:
            out.append((key, v))
    return out
