"""`swarm replay` with real processes: a lockstep run happens again event by event; a changed
record is found at its first difference; the GIF is drawn from the recorded truth."""

from __future__ import annotations

import json
import shutil

import pytest

from tests.integration.conftest import CONFIGS, swarm

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    rd = tmp_path_factory.mktemp("rec") / "run"
    r = swarm("up", str(CONFIGS / "ctf1.toml"), "--seed", "5", "--sim-seconds", "40", "--run-dir", str(rd),
              "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    return rd


def test_a_lockstep_run_replays_exactly_and_draws_a_gif(recorded, tmp_path):
    gif = tmp_path / "run.gif"
    r = swarm("replay", str(recorded), "--out", str(tmp_path / "again"), "--gif", str(gif), "--frames", "20")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "replay matches" in r.stdout
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 20
    assert len((recorded / "truth.jsonl").read_text().splitlines()) >= 40


def test_a_changed_record_is_found_where_it_first_differs(recorded, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(recorded, run, ignore=shutil.ignore_patterns("replay*"))
    lines = (run / "events.jsonl").read_text().splitlines()
    i = next(n for n, line in enumerate(lines) if json.loads(line)["kind"] == "picked")
    ev = json.loads(lines[i])
    ev["tick"] += 1
    lines[i] = json.dumps(ev)
    (run / "events.jsonl").write_text("\n".join(lines) + "\n")
    r = swarm("replay", str(run), "--out", str(tmp_path / "again"))
    assert r.returncode == 1, r.stdout + r.stderr
    assert f"events differ first at event {i + 1}: recorded picked at tick {ev['tick']}" in r.stdout


def test_a_realtime_run_is_refused_in_one_line(recorded, tmp_path):
    run = tmp_path / "rt"
    shutil.copytree(recorded, run, ignore=shutil.ignore_patterns("replay*"))
    cfg = run / "config.toml"
    cfg.write_text(cfg.read_text().replace('clock = "lockstep"', 'clock = "realtime"'))
    r = swarm("replay", str(run))
    assert r.returncode != 0
    assert r.stderr.strip().count("\n") == 0 and "only lockstep runs are reproducible" in r.stderr
