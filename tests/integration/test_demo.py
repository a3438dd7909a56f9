"""`swarm demo` (what `make demo` runs): six learning, imitating robots in one real PyBullet run,
then what they learned and an animated GIF."""

from __future__ import annotations

import json
import subprocess

import pytest
from PIL import Image

from tests.integration.conftest import events, free_port, swarm, swarm_bg

pytestmark = pytest.mark.integration


@pytest.mark.timeout(600)
def test_demo_runs_learners_that_imitate_and_says_what_they_learned(tmp_path, browser):
    rd = tmp_path / "demo"
    proc = swarm_bg("demo", "--sim-seconds", "150", "--run-dir", str(rd), "--port", str(free_port()))
    url = None
    for line in proc.stdout:
        if "watch it live:" in line:
            url = line.split("watch it live:", 1)[1].strip()
            break
    assert url, proc.stderr.read()[-2000:]
    page = browser.new_page(viewport={"width": 1300, "height": 760})
    page.goto(url)  # the live view of the one-process run, followed from its run directory
    page.wait_for_function("window.view && window.view.ready && window.view.frames > 3 && "
                           "document.querySelectorAll('#robots tbody tr').length == 6", timeout=120000)
    rest, err = proc.communicate(timeout=500)
    out = subprocess.CompletedProcess(proc.args, proc.returncode, rest, err)
    assert out.returncode == 0, out.stderr[-2000:]
    learned = json.loads((rd / "learned.json").read_text())
    assert len(learned["robots"]) == 6
    assert all(r["controller"] == "learning" for r in learned["robots"].values())
    delivered = [e for e in events(rd) if e["kind"] == "delivered"]
    assert delivered and sum(sum(s["deliveries"].values()) for s in learned["spans"]) == len(delivered)
    assert sum(r.get("imitation_episodes", 0) for r in learned["robots"].values()) > 0  # they imitate
    assert sum(sum(r["imported_from"].values()) for r in learned["robots"].values()) > 0
    with Image.open(rd / "run.gif") as gif:
        assert gif.n_frames > 10
    assert "deliveries per base over time" in out.stdout and str(rd) in out.stdout
    assert "per robot" in out.stdout and "imported" in out.stdout
    # played back, the view shows each imitating robot's last recognition (`swarm imitation`'s)
    view = swarm_bg("view", str(rd), "--port", str(free_port()))
    try:
        url = next(line.split(" on ", 1)[1].split()[0] for line in view.stdout if "swarm view:" in line)
        page.goto(url)
        page.wait_for_function("window.view && window.view.ready && "
                               "document.querySelectorAll('#robots .seg').length > 0", timeout=30000)
        shown = page.evaluate("window.view.recognitions")
        logs = {f.stem: json.loads(f.read_text())["controller"]["imitation"]["log"]
                for f in (rd / "knowledge").glob("*.json")}
        assert shown and all(shown[r]["timeline"] == logs[r][-1]["timeline"] for r in shown)
    finally:
        view.terminate()
        view.wait(30)


def test_demo_refuses_a_directory_that_holds_a_run(tmp_path):
    (tmp_path / "events.jsonl").write_text("")
    out = swarm("demo", "--run-dir", str(tmp_path))
    assert out.returncode == 2 and out.stderr.strip().startswith("error:") and "already holds" in out.stderr
