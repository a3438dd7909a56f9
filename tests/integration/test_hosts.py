"""Robots on other hosts (issue 8): three network namespaces joined by veth links stand for three
machines. Router and world run in one ("hub"), robot r1 and r2 each in their own, connecting by
address with --connect; the world's counters show their deliveries. The test creates the
namespaces and links and removes them; it skips, saying why, where it may not (not root, no
iproute2, no netns support)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import uuid

import pytest

from tests.integration.conftest import CONFIGS, ENV, ROOT, wait_for_files

pytestmark = pytest.mark.integration


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=20)


@pytest.fixture
def hosts():
    """{name: (namespace, address the hub is reached at)} for hub, h1, h2; removed afterwards."""
    if shutil.which("ip") is None:
        pytest.skip("iproute2 (`ip`) is not installed")
    if os.geteuid() != 0:
        pytest.skip("creating network namespaces needs root (CAP_NET_ADMIN)")
    tag = uuid.uuid4().hex[:6]
    names = {n: f"sw{tag}{n}" for n in ("hub", "h1", "h2")}
    made: list[str] = []
    try:
        for ns in names.values():
            try:
                _ip("netns", "add", ns)
            except subprocess.CalledProcessError as e:
                pytest.skip(f"cannot create network namespaces here: {e.stderr.strip()}")
            made.append(ns)
            _ip("-n", ns, "link", "set", "lo", "up")
        for i, h in ((1, "h1"), (2, "h2")):
            a, b = f"v{tag}{i}a", f"v{tag}{i}b"
            _ip("link", "add", a, "netns", names["hub"], "type", "veth", "peer", "name", b, "netns", names[h])
            _ip("-n", names["hub"], "addr", "add", f"10.77.{i}.1/24", "dev", a)
            _ip("-n", names[h], "addr", "add", f"10.77.{i}.2/24", "dev", b)
            _ip("-n", names["hub"], "link", "set", a, "up")
            _ip("-n", names[h], "link", "set", b, "up")
        yield {"hub": (names["hub"], "127.0.0.1"), "h1": (names["h1"], "10.77.1.1"),
               "h2": (names["h2"], "10.77.2.1")}
    finally:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=20)


def _in(ns: str, *args: str, log) -> subprocess.Popen:
    return subprocess.Popen(["ip", "netns", "exec", ns, sys.executable, "-m", "swarm", *args],
                            stdout=log, stderr=subprocess.STDOUT, env=ENV, cwd=ROOT)


def test_robots_in_other_namespaces_deliver_through_a_router_reached_by_address(hosts, tmp_path):
    cfg = tmp_path / "two.toml"
    text = (CONFIGS / "ctf1.toml").read_text()
    block = 'controller = "scripted"\ntarget_base = "yellow"\n'
    assert block in text
    second = '\n[[robots]]\nid = "r2"\nposition = [1.2, -2.0]\n' + block
    cfg.write_text(text.replace(block, block + second, 1))
    hub, _ = hosts["hub"]
    logs = {n: open(tmp_path / f"{n}.log", "w") for n in ("router", "world", "r1", "r2")}
    procs = []
    try:
        procs.append(_in(hub, "router", "--listen", "tcp/0.0.0.0:7447", log=logs["router"]))
        # no wait here: robots and world retry their connect for up to 20 s (--connect-timeout)
        for rid, h in (("r1", "h1"), ("r2", "h2")):
            ns, addr = hosts[h]
            procs.append(_in(ns, "robot", str(cfg), "--id", rid, "--connect", f"tcp/{addr}:7447",
                             "--connect-timeout", "20", log=logs[rid]))
        world = _in(hub, "world", str(cfg), "--connect", "tcp/127.0.0.1:7447", "--sim-seconds", "120",
                    "--run-dir", str(tmp_path / "run"), "--connect-timeout", "20", log=logs["world"])
        assert world.wait(timeout=240) == 0, (tmp_path / "world.log").read_text()[-2000:]
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs.values():
            f.close()
    out = (tmp_path / "world.log").read_text()
    found = re.search(r"world finished: .*'deliveries': (\d+)", out)
    assert found, out[-2000:]
    assert int(found.group(1)) >= 2, out[-2000:]
    assert "'late': 0.0" in found.group(0), "both robots answered every tick across the links"
    for rid in ("r1", "r2"):
        assert "alive" in (tmp_path / f"{rid}.log").read_text()


PAGE = """
import json, sys
from playwright.sync_api import sync_playwright
with sync_playwright() as p:
    b = p.chromium.launch(executable_path=sys.argv[2], args=["--no-sandbox"])
    page = b.new_page()
    page.goto(sys.argv[1])
    page.wait_for_function("window.view && window.view.ready && "
                           "document.querySelectorAll('#robots tbody tr').length == 6 && "
                           "window.view.ticker.some(l => l.includes(' delivered '))", timeout=180000)
    print(json.dumps({"rows": page.locator("#robots tbody tr").count(),
                      "ticker": page.evaluate("window.view.ticker")}))
    b.close()
"""


def test_the_view_on_another_host_shows_the_fleet(hosts, tmp_path):
    """`swarm view --connect tcp/<hub>:7447` in namespace h1, a browser there too, the fleet in
    the hub: the page shows its six robots and a delivery the world made."""
    from tests.integration.conftest import CHROMIUM

    assert CHROMIUM, "chromium is not installed (make test installs it with apt-get)"
    hub, _ = hosts["hub"]
    ns, addr = hosts["h1"]
    logs = {n: open(tmp_path / f"{n}.log", "w") for n in ("up", "view")}
    run = tmp_path / "run"
    procs = []
    try:
        procs.append(_in(hub, "up", str(CONFIGS / "ctf3.toml"), "--listen", "tcp/0.0.0.0:7447",
                         "--sim-seconds", "900", "--quiet", "--run-dir", str(run), log=logs["up"]))
        procs.append(_in(ns, "view", "--connect", f"tcp/{addr}:7447", "--config",
                         str(CONFIGS / "ctf3.toml"), "--port", "8080", "--connect-timeout", "30",
                         log=logs["view"]))
        wait_for_files(tmp_path, lambda: "swarm view:" in (tmp_path / "view.log").read_text(), 90,
                       "swarm view to serve", procs[-1])
        page = subprocess.run(["ip", "netns", "exec", ns, sys.executable, "-c", PAGE,
                               "http://127.0.0.1:8080/", CHROMIUM], capture_output=True, text=True,
                              env=ENV, cwd=ROOT, timeout=300)
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(60)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs.values():
            f.close()
    assert page.returncode == 0, page.stderr[-2000:] + (tmp_path / "view.log").read_text()[-2000:]
    seen = json.loads(page.stdout.strip().splitlines()[-1])
    assert seen["rows"] == 6
    delivered = [e for e in (json.loads(line) for line in
                             (run / "events.jsonl").read_text().splitlines()) if e["kind"] == "delivered"]
    shown = [line for line in seen["ticker"] if " delivered " in line]
    assert shown and all(any(e["robot"] in line and abs(e["t"] - float(line.split()[0][2:])) < 0.051
                             for e in delivered) for line in shown)
