"""`swarm view` in a real browser (Debian's chromium driven by Playwright) against a real fleet
and a recorded run: the page shows as many robots as the fleet has, a delivery reaches the
ticker, and a screenshot has robots where the world's truth puts them."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import time

import pytest
from PIL import Image

from tests.integration.conftest import CONFIGS, events, free_port, swarm, swarm_bg

pytestmark = pytest.mark.integration


def _stop(*procs: subprocess.Popen | None) -> None:
    for p in procs:
        if p is not None:
            p.terminate()
            p.wait(60)


def _serving(proc: subprocess.Popen, timeout: float = 60.0) -> str:
    """The URL `swarm view` prints once it serves."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if "swarm view:" in line:
            return line.split(" on ", 1)[1].split()[0]
        if proc.poll() is not None:
            pytest.fail(f"swarm view exited {proc.returncode}: {proc.stderr.read()[-2000:]}")
    pytest.fail("swarm view did not start serving")


def _robots_drawn_where_the_frame_says(page) -> dict:
    """Screenshot the canvas; every robot of the frame the page drew has its outline (black) or
    fill (LED colour, not white) at its pixel. Returns that frame."""
    page.evaluate("window.view.frozen = true")  # no redraw between reading and screenshot
    frame = page.evaluate("window.view.drawn")
    png = page.locator("#arena").screenshot()
    img = Image.open(io.BytesIO(png)).convert("RGB")
    sx = img.width / page.evaluate("document.getElementById('arena').width")  # CSS / canvas pixels
    sy = img.height / page.evaluate("document.getElementById('arena').height")
    for rid, x, y, _yaw, _led in frame["robots"]:
        px, py, k = page.evaluate(f"window.view.toPixel({x}, {y})")
        near = [img.getpixel((int(px * sx) + dx, int(py * sy) + dy))
                for dx in (-2, 0, 2) for dy in (-2, 0, 2)]
        assert any(c != (255, 255, 255) for c in near), f"no robot drawn at {rid}'s place"
    page.evaluate("window.view.frozen = false")
    return frame


@pytest.mark.timeout(400)
def test_live_view_of_a_fleet(tmp_path, endpoint, browser):
    run = tmp_path / "run"
    fleet = swarm_bg("up", str(CONFIGS / "ctf3.toml"), "--sim-seconds", "900", "--listen", endpoint,
                     "--run-dir", str(run), "--quiet", "--seed", "3")
    view = None
    try:
        port = free_port()
        view = swarm_bg("view", "--connect", endpoint, "--config", str(CONFIGS / "ctf3.toml"),
                        "--port", str(port))
        url = _serving(view)
        page = browser.new_page(viewport={"width": 1300, "height": 760})
        page.goto(url)
        page.wait_for_function("window.view && window.view.ready", timeout=30000)
        page.wait_for_function("document.querySelectorAll('#robots tbody tr').length == 6 && "
                               "window.view.ticker.some(l => l.includes('delivered'))",
                               timeout=240000)
        frame = _robots_drawn_where_the_frame_says(page)
        assert len(frame["robots"]) == 6
        ticker = page.evaluate("window.view.ticker")
        shown = [line for line in ticker if " delivered " in line]
        # each delivery in the ticker is one of the world's events
        got = [e for e in events(run) if e["kind"] == "delivered"]
        for line in shown:
            t = float(line.split()[0][2:])
            assert any(abs(e["t"] - t) < 0.051 and e["robot"] in line for e in got), line
        late = [e for e in events(run) if e["kind"] == "late"]
        assert page.locator("#late").inner_text().startswith("late commands ")
        assert int(page.locator("#late").inner_text().split()[-1]) <= len(late)
        rows = page.locator("#robots tbody tr").all_inner_texts()
        assert sum("scripted" in r for r in rows) == 6  # the controllers, from the robots' status
    finally:
        _stop(view, fleet)
    # the frame the page drew is the world's truth for that tick
    truth = {json.loads(line)["tick"]: json.loads(line) for line in
             (run / "truth.jsonl").read_text().splitlines()}
    assert frame["tick"] in truth
    want = {r[0]: r[1:3] for r in truth[frame["tick"]]["robots"]}
    for rid, x, y, _yaw, _led in frame["robots"]:
        assert want[rid] == pytest.approx([x, y], abs=1e-3)


@pytest.mark.timeout(300)
def test_recorded_run_plays_pauses_and_seeks(tmp_path, browser):
    run = tmp_path / "run"
    out = swarm("up", str(CONFIGS / "ctf3.toml"), "--engine", "inproc", "--sim-seconds", "200",
                "--run-dir", str(run), "--seed", "2")
    assert out.returncode == 0, out.stderr[-2000:]
    view = swarm_bg("view", str(run), "--port", str(free_port()))
    try:
        url = _serving(view)
        page = browser.new_page(viewport={"width": 1300, "height": 760})
        page.goto(url)
        page.wait_for_function("window.view && window.view.ready && window.view.frames > 5",
                               timeout=30000)
        page.evaluate("window.view.pause()")
        n = page.evaluate("window.view.frames")
        # sixty animation frames of the page's own player loop (about 1 s) go by: nothing drawn
        page.evaluate("new Promise(done => { let k = 0; const f = () => ++k > 60 ? done() : "
                      "requestAnimationFrame(f); requestAnimationFrame(f); })")
        assert page.evaluate("window.view.frames") == n  # paused
        truth = [json.loads(line) for line in (run / "truth.jsonl").read_text().splitlines()]
        page.evaluate(f"window.view.seek({len(truth) - 1})")
        frame = _robots_drawn_where_the_frame_says(page)
        assert frame["tick"] == truth[-1]["tick"] and len(frame["robots"]) == 6
        delivered = [e for e in events(run) if e["kind"] == "delivered" and e["t"] <= frame["t"]]
        ticker = page.evaluate("window.view.ticker")
        assert len([line for line in ticker if " delivered " in line]) == len(delivered) > 0
        page.evaluate("window.view.seek(0)")  # back to the start: the counts start again
        assert page.evaluate("window.view.drawn.tick") == truth[0]["tick"]
        assert not any(" delivered " in line for line in page.evaluate("window.view.ticker"))
    finally:
        _stop(view)


def test_view_refuses_a_directory_that_is_not_a_run(tmp_path):
    out = swarm("view", str(tmp_path))
    assert out.returncode == 2 and out.stderr.startswith("error:") and "config.toml" in out.stderr


@contextlib.contextmanager
def _secure_fleet_in_view(tmp_path, endpoint, browser, name: str, sim_seconds: float):
    """A secure fleet of configs/<name>.toml and `swarm view` attached to it with the monitor's
    credentials; yields (run directory, page) and stops both."""
    from tests.integration.conftest import wait_for_files

    config = CONFIGS / f"{name}.toml"
    run = tmp_path / "run"
    fleet = swarm_bg("up", str(config), "--secure", "--sim-seconds", str(sim_seconds),
                     "--listen", endpoint, "--run-dir", str(run), "--quiet")
    view = None
    try:
        monitor = run / "secrets" / "monitor.json5"
        (run / "secrets").mkdir(parents=True, exist_ok=True)
        wait_for_files(run / "secrets", monitor.exists, 60, f"{monitor} to appear")
        view = swarm_bg("view", "--connect", endpoint, "--fleet", name, "--zenoh-config",
                        str(monitor), "--config", str(config), "--port", str(free_port()))
        page = browser.new_page(viewport={"width": 1300, "height": 760})
        page.goto(_serving(view))
        yield run, page
    finally:
        _stop(view, fleet)


@pytest.mark.timeout(400)
def test_live_view_of_a_secure_fleet_with_the_monitors_credentials(tmp_path, endpoint, browser):
    with _secure_fleet_in_view(tmp_path, endpoint, browser, "ctf3", 900) as (_, page):
        page.wait_for_function("window.view && window.view.ready && "
                               "document.querySelectorAll('#robots tbody tr').length == 6 && "
                               "window.view.ticker.some(l => l.includes(' delivered '))",
                               timeout=240000)


def test_view_of_an_unreachable_router_is_one_line(tmp_path):
    out = swarm("view", "--connect", f"tcp/127.0.0.1:{free_port()}", "--fleet", "x",
                "--connect-timeout", "1", "--port", str(free_port()))
    assert out.returncode == 2 and out.stderr.strip().startswith("error: router unreachable")
    assert len(out.stderr.strip().splitlines()) == 1


def test_view_on_a_port_in_use_is_one_line(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        out = swarm("view", str(tmp_path), "--port", str(s.getsockname()[1]))
    assert out.returncode == 2 and out.stderr.startswith("error: --port ")
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.timeout(600)
def test_live_view_shows_recognitions_and_restarts_from_the_bus(tmp_path, endpoint, browser):
    """A secure fleet of learning, imitating robots (the demo's): with the monitor's credentials
    the page gets each imitator's newest recognition from robot/<id>/recognition and a killed
    robot's restart from supervisor/events, not from files."""
    import os
    import signal

    with _secure_fleet_in_view(tmp_path, endpoint, browser, "demo", 3000) as (run, page):
        page.wait_for_function("window.view && window.view.ready && "
                               "Object.keys(window.view.recognitions).length > 0", timeout=400000)
        recs = page.evaluate("window.view.recognitions")
        ids = {r["id"] for r in page.evaluate("window.view.scene.robots")}
        for rid, rec in recs.items():
            assert rid in ids and rec["demonstrator"] in ids - {rid}
            assert rec["t_start"] <= rec["t_end"] and rec["imported"] >= 0
            assert all(rec["t_start"] - 1e-6 <= a <= b <= rec["t_end"] + 1e-6
                       for a, b, _ in rec["timeline"])
        assert page.locator("#robots tbody tr").count() == len(ids)
        victim = sorted(ids)[0]
        pid = json.loads((run / "processes.json").read_text())[victim]["pid"]
        os.kill(pid, signal.SIGKILL)
        page.wait_for_function(f"window.view.ticker.some(l => l.includes('restart {victim}'))",
                               timeout=120000)
    assert any(e["kind"] == "restart" and e["robot"] == victim for e in events(run))
