"""`swarm world` alone against a router and a robot played by the test (a real bus client)."""

from __future__ import annotations

import json
import threading

import pytest

from swarm.bus.node import Node
from swarm.bus.session import SessionSpec
from swarm.protocol import Command, Perception, WorldEvent
from tests.integration.conftest import CONFIGS, Waiter, swarm, swarm_bg

pytestmark = pytest.mark.integration


def config(tmp_path, **world) -> str:
    text = (CONFIGS / "ctf1.toml").read_text()
    extra = "".join(f"{k} = {v}\n" for k, v in world.items())
    path = tmp_path / "ctf1.toml"
    path.write_text(text.replace('clock = "lockstep"\n', f'clock = "lockstep"\n{extra}'))
    return str(path)


def test_world_waits_for_robots_then_fails_clearly(tmp_path, endpoint):
    with Node(SessionSpec(mode="router", listen=(endpoint,)), "ctf1"):
        r = swarm("world", config(tmp_path, start_timeout=1.0), "--connect", endpoint)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == (
        "error: robots not alive after 1 s: r1 (start them with `swarm robot CONFIG --id ID`)")


def test_late_robot_keeps_its_command_and_is_recorded(tmp_path, endpoint):
    """The robot answers every tick but 5, 6 and 7; the world records `late` and goes on."""
    silent = {5, 6, 7}
    with Node(SessionSpec(mode="router", listen=(endpoint,)), "ctf1") as node:
        evs = Waiter()
        node.subscribe(node.keys.events(), WorldEvent, evs)
        cmd = node.publisher(node.keys.cmd("r1"), lossless=True)
        answered: list[int] = []
        speed: dict[int, float] = {}
        lock = threading.Lock()

        def on_perception(_key: str, p: Perception) -> None:
            speed[p.tick] = p.self_state.v
            if p.tick not in silent:
                with lock:
                    answered.append(p.tick)
                cmd.put(Command(tick=p.tick, motor=(0.5, 0.0)))

        node.subscribe(node.keys.perception("r1"), Perception, on_perception)
        node.declare_alive("robot", "r1")
        proc = swarm_bg("world", config(tmp_path, lockstep_deadline=1.0), "--connect", endpoint,
                        "--sim-seconds", "2")
        try:
            end = evs.wait(lambda k, e: e.kind == "end", timeout=120)[1]
            proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
    assert proc.returncode == 0
    late = [e for _, e in evs.items if e.kind == "late"]
    assert [(e.tick, e.robot) for e in late] == [(5, "r1"), (6, "r1"), (7, "r1")]
    assert end.detail["late"] == 3 and end.detail["ticks"] == 20
    assert answered == [t for t in range(20) if t not in silent]
    # the command of tick 4 (half speed ahead) was kept while the robot was late
    assert speed[8] > 0.05 and abs(speed[8] - speed[5]) < 0.03


@pytest.mark.timeout(300)
def test_world_resume_goes_on_from_the_snapshot_when_there_is_one(tmp_path, endpoint):
    """`swarm world --resume` (docker compose restarts): from RUN_DIR/world_state.json at its
    own tick; without a snapshot it starts afresh; without --run-dir it refuses."""
    cfg = config(tmp_path)
    rd = tmp_path / "run"
    assert swarm("up", cfg, "--sim-seconds", "30", "--run-dir", str(rd), "--quiet").returncode == 0
    snap = json.loads((rd / "world_state.json").read_text())
    with Node(SessionSpec(mode="router", listen=(endpoint,)), "ctf1"):
        robot = swarm_bg("robot", cfg, "--id", "r1", "--connect", endpoint)
        try:
            again = swarm("world", cfg, "--connect", endpoint, "--run-dir", str(rd), "--resume",
                          "--sim-seconds", str(snap["sim"]["tick"] / 10 + 5))
            fresh = swarm("world", cfg, "--connect", endpoint, "--run-dir", str(tmp_path / "new"),
                          "--resume", "--sim-seconds", "3")
        finally:
            robot.terminate()
            robot.wait(30)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"world resumed from its snapshot of tick {snap['sim']['tick']}" in again.stderr
    assert fresh.returncode == 0 and "resumed" not in fresh.stderr
    assert (tmp_path / "new" / "world_state.json").exists()  # --run-dir made when missing
    bad = swarm("world", cfg, "--connect", endpoint, "--resume")
    assert bad.returncode == 2 and "--resume needs --run-dir" in bad.stderr
