"""The run directory's module (swarm/rundir.py): its paths, its writers and readers, and the wall
that keeps every run file's name in it (as tests/test_layering.py does for key expressions)."""

from __future__ import annotations

import ast
import json
import sys
from pathlib import Path

import pytest

from swarm import rundir
from swarm.rundir import (
    BadLine,
    RunDir,
    append_jsonl,
    atomic_write_bytes,
    atomic_write_json,
    csv_text,
    previous,
    read_jsonl,
)

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*ROOT.glob("swarm/**/*.py"), *ROOT.glob("world/**/*.py")])
LAYERS = ("motivation", "strategy", "skill", "imitation", "affordance")


def rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


# ------------------------------------------------------------------ the wall


def _code_strings(tree: ast.AST) -> list[ast.Constant]:
    """Every string constant of the code: not docstrings, nor a string standing alone as a
    statement (an attribute's documentation); f-string parts count."""
    doc = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr)
           and isinstance(n.value, ast.Constant) and isinstance(n.value.value, str)}
    return [n for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in doc]


def test_sources_are_found():
    assert len(SOURCES) > 20 and ROOT / "swarm" / "rundir.py" in SOURCES


def test_file_names_are_spelled_in_one_module():
    bad = []
    for p in SOURCES:
        if rel(p) == "swarm/rundir.py":
            continue
        tree = ast.parse(p.read_text())
        for node in _code_strings(tree):
            bad += [f"{rel(p)}:{node.lineno}: {name}" for name in rundir.FILES if name in node.value]
        for node in ast.walk(tree):  # run_dir / "logs" and the like
            if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div)
                    and isinstance(node.right, ast.Constant) and node.right.value in rundir.DIRS):
                bad.append(f"{rel(p)}:{node.lineno}: / {node.right.value!r}")
    assert bad == []


def test_the_wall_sees_a_spelled_name():
    tree = ast.parse('"""events.jsonl is documented here."""\nX = 1\n"""and here: summary.json"""\n'
                     'p = rd / "logs"\nq = f"{rd}/events.jsonl"\n')
    assert [n.value for n in _code_strings(tree)] == ["logs", "/events.jsonl"]


def test_rundir_is_pure_stdlib():
    tree = ast.parse((ROOT / "swarm" / "rundir.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0 and node.module
            names.add(node.module.split(".")[0])
    assert names - {"__future__"} <= set(sys.stdlib_module_names), names


def test_the_learning_layers_do_not_import_it():
    for layer in LAYERS:
        for p in ROOT.glob(f"swarm/{layer}/**/*.py"):
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.Import):
                    assert not any(a.name.startswith("swarm.rundir") for a in node.names), rel(p)
                elif isinstance(node, ast.ImportFrom):
                    names = [node.module, *(a.name for a in node.names)]
                    assert (node.module or "") != "swarm.rundir", rel(p)
                    assert not (node.module == "swarm" and "rundir" in names), rel(p)
                    assert not (node.level and "rundir" in names), rel(p)


# ------------------------------------------------------------------ paths


def test_the_paths_of_a_run_directory(tmp_path):
    rd = RunDir(str(tmp_path))
    assert rd.path == tmp_path
    assert (rd.config, rd.events, rd.status, rd.truth, rd.summary) == tuple(
        tmp_path / n for n in ("config.toml", "events.jsonl", "status.jsonl", "truth.jsonl", "summary.json"))
    assert (rd.snapshot, rd.latency, rd.processes, rd.arena) == tuple(
        tmp_path / n for n in ("world_state.json", "latency.json", "processes.json", "arena.png"))
    assert (rd.learned, rd.animation, rd.up_log, rd.failed) == tuple(
        tmp_path / n for n in ("learned.json", "run.gif", "up.log", "failed.json"))
    assert (rd.logs, rd.knowledge_dir, rd.secrets) == tuple(
        tmp_path / n for n in ("logs", "knowledge", "secrets"))
    assert rd.log("robot-r1") == tmp_path / "logs" / "robot-r1.log"
    assert rd.knowledge("r1") == tmp_path / "knowledge" / "r1.json"
    assert previous(rd.knowledge("r1")) == tmp_path / "knowledge" / "r1.json.prev"


def test_a_run_is_held_once_its_events_are_there(tmp_path):
    rd = RunDir(tmp_path)
    assert not rd.holds_run()
    rd.events.touch()
    assert rd.holds_run()


def test_the_checkpoints_are_the_json_files_only(tmp_path):
    rd = RunDir(tmp_path)
    assert rd.checkpoints() == []
    rd.knowledge_dir.mkdir()
    for name in ("r2.json", "r1.json", "r1.json.prev", "r1.json.tmp"):
        (rd.knowledge_dir / name).write_text("{}")
    assert rd.checkpoints() == [rd.knowledge("r1"), rd.knowledge("r2")]


def test_the_summary_names_the_files_and_the_arena_once_drawn(tmp_path):
    rd = RunDir(tmp_path)
    files = rd.files()
    assert list(files) == ["config", "events", "status", "truth", "summary", "logs"]
    assert files["events"] == str(tmp_path / "events.jsonl")
    rd.arena.write_bytes(b"png")
    assert list(rd.files()) == ["config", "events", "status", "truth", "summary", "arena", "logs"]


# ------------------------------------------------------------------ writers


def test_atomic_write_json_writes_what_json_dumps_gives(tmp_path):
    path = tmp_path / "summary.json"
    data = {"b": [1, 2.5, None], "a": {"x": "é"}}
    atomic_write_json(path, data, indent=2)
    assert path.read_text() == json.dumps(data, indent=2)
    atomic_write_json(path, data, separators=(",", ":"))
    assert path.read_text() == json.dumps(data, separators=(",", ":"))
    atomic_write_json(path, [1])
    assert path.read_text() == "[1]"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"], "no temporary file is left"


def test_a_failed_atomic_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "processes.json"
    atomic_write_json(path, {"old": 1})
    (tmp_path / "processes.json.tmp").mkdir()  # the temporary file cannot be opened
    with pytest.raises(OSError):
        atomic_write_json(path, {"new": 2})
    assert json.loads(path.read_text()) == {"old": 1}
    (tmp_path / "processes.json.tmp").rmdir()
    with pytest.raises(TypeError):  # not JSON: nothing is touched
        atomic_write_json(path, {"new": object()})
    assert json.loads(path.read_text()) == {"old": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["processes.json"]


def test_atomic_write_bytes_may_keep_the_previous_file(tmp_path):
    path = tmp_path / "r1.json"
    atomic_write_bytes(path, b"1", keep_previous=True)
    assert not previous(path).exists()
    atomic_write_bytes(path, b"2", keep_previous=True)
    atomic_write_bytes(path, b"3", keep_previous=True)
    assert (path.read_bytes(), previous(path).read_bytes()) == (b"3", b"2")
    atomic_write_bytes(path, b"4")
    assert (path.read_bytes(), previous(path).read_bytes()) == (b"4", b"2")


def test_append_jsonl_writes_a_line_a_record(tmp_path):
    path = tmp_path / "events.jsonl"
    with open(path, "a") as f:
        append_jsonl(f, {"kind": "start", "tick": 0}, flush=True)
        assert path.read_text() == '{"kind": "start", "tick": 0}\n', "flushed"
        append_jsonl(f, {"kind": "end"})
    assert read_jsonl(path) == [{"kind": "start", "tick": 0}, {"kind": "end"}]


def test_csv_text_is_the_hand_joined_text_and_quotes_what_must_be(tmp_path):
    rows = [["condition", "seed", "d"], ["c", 1, "0.625"], ["c", 2, ""]]
    assert csv_text(rows) == "condition,seed,d\nc,1,0.625\nc,2,\n"
    assert csv_text([["a, b", 'say "x"']]) == '"a, b","say ""x"""\n'
    assert csv_text([["h"]]) == "h\n"


# ------------------------------------------------------------------ reader


def test_read_jsonl_keeps_what_is_whole_of_a_truncated_file(tmp_path):
    path = tmp_path / "status.jsonl"
    path.write_text('{"id": "r1", "t": 0.1}\n\n{"id": "r2", "t": 0.1}\n{"id": "r1", "t"')
    assert read_jsonl(path) == [{"id": "r1", "t": 0.1}, {"id": "r2", "t": 0.1}]
    with pytest.raises(BadLine, match=r"status\.jsonl:4: not a JSON line"):
        read_jsonl(path, strict=True)
    path.write_text('{"id": "r1"}\n\n{"id": "r2"}\n')
    assert read_jsonl(path, strict=True) == [{"id": "r1"}, {"id": "r2"}], "blank lines are no records"


def test_read_jsonl_of_no_file_is_empty(tmp_path):
    assert read_jsonl(tmp_path / "truth.jsonl") == []
    assert read_jsonl(tmp_path / "truth.jsonl", strict=True) == []
    (tmp_path / "truth.jsonl").write_text("")
    assert read_jsonl(tmp_path / "truth.jsonl") == []
