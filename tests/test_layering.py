"""The design's walls (DESIGN.md, STYLE.md rules 1 and 2), checked on the source itself.

zenoh only in swarm/bus/, pybullet only in world/; the layers (motivation, strategy, skill,
imitation, affordance) import neither and read no clock and no file; key expressions are
spelled only in swarm/bus/keys.py.

And what a module loads transitively (DESIGN.md, "Dependencies point one way"): loading a scenario
(`swarm.config`, and `world.sim` in the world process) loads of the layers only their light config
modules, and neither scipy, scikit-learn nor pgmpy; no layer imports the robot process code, the
bus or the processes around them, and importing a layer loads neither zenoh, pybullet, swarm.robot
nor swarm.bus. These run each import in a fresh interpreter, since this one has loaded everything.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("motivation", "strategy", "skill", "imitation", "affordance")
SOURCES = sorted([*ROOT.glob("swarm/**/*.py"), *ROOT.glob("world/**/*.py")])


def imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def test_sources_are_found():
    assert len(SOURCES) > 20


def test_zenoh_only_in_bus():
    bad = [rel(p) for p in SOURCES if "zenoh" in imported(p) and not rel(p).startswith("swarm/bus/")]
    assert bad == []


def test_pybullet_only_in_world():
    bad = [rel(p) for p in SOURCES if "pybullet" in imported(p) and not rel(p).startswith("world/")]
    assert bad == []


def test_layers_are_pure():
    for layer in LAYERS:
        for p in ROOT.glob(f"swarm/{layer}/**/*.py"):
            names = imported(p)
            assert not names & {"zenoh", "pybullet", "time", "datetime", "socket", "world"}, rel(p)
            text = p.read_text()
            assert not re.search(r"\bopen\(|\.read_text\(|\.write_text\(", text), rel(p)


def test_keys_are_spelled_in_one_module():
    pattern = re.compile(r"""["']swarm/(\{|[a-z*])|/robot/\{|/alive/""")
    bad = []
    for p in SOURCES:
        if rel(p) == "swarm/bus/keys.py":
            continue
        for i, line in enumerate(p.read_text().splitlines(), 1):
            code = line.split("#")[0]
            if pattern.search(code) and not code.strip().startswith(('"""', "'''")):
                bad.append(f"{rel(p)}:{i}: {line.strip()}")
    assert bad == []


# --- what a module loads, transitively ---------------------------------------------------------

HEAVY = ("scipy", "sklearn", "pgmpy")
"""The learning layers' numerical libraries: a scenario's loader and the world need none of them."""

LIGHT = {f"swarm.{layer}" for layer in LAYERS} | {f"swarm.{layer}.config" for layer in LAYERS}
"""What of the layers loading a scenario may load: each package (cheap, its names resolved on first
use) and its config dataclasses."""

PROCESS_CODE = ("swarm.robot", "swarm.bus", "swarm.fleet", "swarm.experiment", "swarm.view",
                "swarm.cli", "swarm.env")
"""The code that wires the layers into processes; layers below it do not import it."""


def loaded_by(statement: str) -> set[str]:
    """The modules a fresh interpreter has loaded after `statement` (run from the repository, so it
    imports this checkout)."""
    code = f"import sys\n{statement}\nprint('\\n'.join(sorted(sys.modules)))"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def within(names: set[str], packages: tuple[str, ...]) -> list[str]:
    """The names that are one of `packages` or inside one."""
    return sorted(n for n in names if n in packages or n.startswith(tuple(f"{p}." for p in packages)))


def imported_modules(path: Path) -> set[str]:
    """Every module `path` imports, dotted and absolute, at any depth (function-level imports too);
    `from a import b` gives both a and a.b, since b may be a module."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, *([base] if base else [])])
            names.add(base)
            names.update(f"{base}.{a.name}" for a in node.names)
    return names


@pytest.mark.parametrize("module", ["swarm.config", "world.sim"])
def test_loading_a_scenario_loads_no_learning_algorithm(module):
    loaded = loaded_by(f"import {module}")
    learning = [n for n in within(loaded, tuple(f"swarm.{layer}" for layer in LAYERS)) if n not in LIGHT]
    libraries = sorted({n.split(".")[0] for n in within(loaded, HEAVY)})
    assert (learning, libraries) == ([], []), f"import {module} loads {learning} and {libraries}"
    assert within(loaded, ("swarm.robot", "swarm.bus", "zenoh")) == []


def test_world_imports_no_learning_algorithm():
    for p in ROOT.glob("world/**/*.py"):
        layers = within(imported_modules(p), tuple(f"swarm.{layer}" for layer in LAYERS))
        assert [n for n in layers if n not in LIGHT] == [], rel(p)


def test_layers_import_no_process_code():
    bad = []
    for layer in LAYERS:
        for p in sorted(ROOT.glob(f"swarm/{layer}/**/*.py")):
            bad.extend(f"{rel(p)}: {n}" for n in within(imported_modules(p), PROCESS_CODE))
    assert bad == [], f"layers import process code: {bad}"


@pytest.mark.parametrize("layer", LAYERS)
def test_importing_a_layer_loads_no_bus_simulator_or_robot(layer):
    """The package and every module in it."""
    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts)
                     for p in ROOT.glob(f"swarm/{layer}/**/*.py") if p.name != "__init__.py")
    assert modules
    loaded = loaded_by("\n".join(f"import {m}" for m in [f"swarm.{layer}", *modules]))
    bad = within(loaded, ("zenoh", "pybullet", "swarm.robot", "swarm.bus"))
    assert bad == [], f"importing swarm.{layer} loads {bad}"
