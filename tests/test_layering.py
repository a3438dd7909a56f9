"""The design's walls (DESIGN.md, STYLE.md rules 1 and 2), checked on the source itself.

zenoh only in swarm/bus/, pybullet only in world/; the layers (motivation, strategy, skill,
imitation, affordance) import neither and read no clock and no file; key expressions are
spelled only in swarm/bus/keys.py.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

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
