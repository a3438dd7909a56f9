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
from swarm import params
from swarm.errors import ConfigError
from swarm.params import Invalid, Params, param

METRICS = ("time", "reward_rate", "base_share", "homogeneity", "failures", "experience",
           "regions", "imitated")
"""Metrics an experiment can ask for."""
PLOTS = ("time", "reward_rate", "base_share", "homogeneity", "failures", "experience", "regions",
         "imitated", "skill_map", "models")
"""Plots an experiment can ask for."""


@dataclass(frozen=True)
class ExperimentTable(Params, key="experiment"):
    """The `[experiment]` table as written (see the module docstring); `load` makes the
    `Experiment` of it."""

    name: str
    scenario: str
    """The scenario file, relative to the experiment file."""
    seeds: int | tuple[int, ...] = param(10)
    """A count (seeds 1..N) or a list of seeds."""
    sim_seconds: float | None = param(None, gt=0.0)
    episodes: int | None = param(None, lo=1)
    until_explored: bool = param(False)
    max_sim_seconds: float = param(3600.0, gt=0.0)
    compare: tuple[str, str] | None = param(None)
    metrics: tuple[str, ...] = param(METRICS[:5], choices=METRICS)
    plots: tuple[str, ...] = param(PLOTS[:4], choices=PLOTS)
    description: str = param("")
    max_episode_index: int | None = param(None)
    engine: str = param("inproc", choices=("inproc", "fleet"))

    def check(self) -> None:
        s = self.seeds
        if isinstance(s, tuple):
            if len(set(s)) != len(s):
                raise Invalid("seeds", f"duplicates: {list(s)!r}")
        if not (s >= 1 if isinstance(s, int) else s and min(s) >= 0):
            shown = list(s) if isinstance(s, tuple) else s
            raise Invalid("seeds", f"{shown!r} is not allowed; use a positive count or a list of "
                          "non-negative integers")
        if (self.sim_seconds is not None) + (self.episodes is not None) + self.until_explored != 1:
            raise Invalid(None, "give exactly one stop rule: experiment.sim_seconds, "
                          "experiment.episodes or experiment.until_explored = true")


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
    if not isinstance(data.get("experiment"), dict):
        raise ConfigError(f"{where}: missing [experiment] table")
    try:
        ex = params.build(ExperimentTable, data["experiment"], "experiment")
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    scen_path = (p.parent / ex.scenario).resolve()
    try:
        base = tomllib.loads(scen_path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{where}: experiment.scenario: file not found: {scen_path}") from None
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
    compare = ex.compare if ex.compare is not None else tuple(names[:2]) if len(names) >= 2 else None
    if compare is not None and any(c not in names for c in compare):
        raise ConfigError(f"{where}: experiment.compare: {list(compare)!r} must name two of the "
                          f"conditions {', '.join(names)}")
    thesis = data.get("thesis", {})
    if not isinstance(thesis, dict) or any(
            k not in METRICS + PLOTS or not isinstance(v, dict) for k, v in thesis.items()):
        raise ConfigError(f"{where}: [thesis.METRIC] tables must name a metric or plot of "
                          f"{', '.join(dict.fromkeys(METRICS + PLOTS))}")
    if ex.engine == "inproc":
        realtime = [c.name for c in conditions if c.scenario.world.clock != "lockstep"]
        if realtime:
            raise ConfigError(f"{where}: experiment.engine = 'inproc' runs lockstep only; condition "
                              f"{realtime[0]!r} has another world.clock (use engine = 'fleet')")
    return Experiment(
        name=ex.name, path=p.resolve(), scenario_path=scen_path,
        seeds=ex.seeds if isinstance(ex.seeds, tuple) else tuple(range(1, ex.seeds + 1)),
        conditions=tuple(conditions), sim_seconds=ex.sim_seconds, episodes=ex.episodes,
        until_explored=ex.until_explored, max_sim_seconds=ex.max_sim_seconds, compare=compare,
        metrics=ex.metrics, plots=ex.plots,
        thesis={k: {kk: str(vv) for kk, vv in v.items()} for k, v in thesis.items()},
        description=ex.description, max_episode_index=ex.max_episode_index, engine=ex.engine)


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
