"""The fork server of `swarm up` (swarm/fleet/zygote.py): robots forked from one process that
imported the scientific stack, reparented to the supervisor, with the request's environment,
log and argv; `--spawn-robots` starts them as before."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from swarm.fleet.spawn import PARENT_ENV, THREAD_ENV
from swarm.fleet.zygote import Forked, Zygote, become_subreaper
from tests.integration.conftest import CONFIGS, swarm

pytestmark = pytest.mark.integration


@pytest.fixture
def zygote(tmp_path):
    if not become_subreaper():
        pytest.skip("no PR_SET_CHILD_SUBREAPER here")
    z = Zygote(tmp_path / "zygote.log", THREAD_ENV)
    yield z
    z.close()


def test_a_forked_robot_is_our_child_with_the_requests_env_log_and_argv(tmp_path, zygote):
    bad = tmp_path / "bad.toml"
    bad.write_text("[world\n")
    log = tmp_path / "robot.log"
    env = {**os.environ, **THREAD_ENV, PARENT_ENV: str(os.getpid()), "SWARM_TEST_MARK": "x1"}
    child = zygote.fork([sys.executable, "-m", "swarm", "robot", str(bad), "--id", "r1"], env, log)
    assert isinstance(child, Forked)
    assert child.wait(60) == 2  # a clear one-line config error, as a spawned robot gives
    assert "bad.toml" in log.read_text() and "Traceback" not in log.read_text()
    assert child.poll() == 2  # reaped by us: the supervisor's waitpid works on it
    assert "forked pid" in (tmp_path / "zygote.log").read_text()


def test_a_forked_process_reports_the_signal_that_ended_it(tmp_path, zygote):
    cfg = tmp_path / "ctf1.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text())
    env = {**os.environ, **THREAD_ENV, PARENT_ENV: str(os.getpid())}
    # no router to connect to: the robot waits for one (connect timeout 60 s) until killed
    child = zygote.fork([sys.executable, "-m", "swarm", "robot", str(cfg), "--id", "r1",
                         "--connect", "tcp/127.0.0.1:9", "--connect-timeout", "60"],
                        env, tmp_path / "r.log")
    with pytest.raises(subprocess.TimeoutExpired):
        child.wait(0.2)
    child.kill()
    assert child.wait(30) == -signal.SIGKILL
    # only `python -m swarm robot ...` is forked; `Child.start` spawns anything else
    assert not Zygote.usable([sys.executable, "-m", "swarm", "world", str(cfg)])


def test_swarm_up_forks_its_robots_and_spawn_robots_does_not(tmp_path):
    for flag, forked in (([], True), (["--spawn-robots"], False)):
        rd = tmp_path / ("fork" if forked else "spawn")
        r = swarm("up", str(CONFIGS / "ctf3.toml"), "--sim-seconds", "20", "--run-dir", str(rd),
                  "--quiet", *flag)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "deliveries" in r.stdout
        zlog = rd / "logs" / "zygote.log"
        assert zlog.exists() == forked
        if forked:
            text = zlog.read_text()
            assert all(f"--id {rid}" in text for rid in ("r1", "r4", "b1", "b2")), text


def test_the_fork_server_freezes_what_it_imported_so_children_never_walk_it():
    """gc.freeze after the imports: a forked robot's collections skip the inherited objects
    (walking them copied the shared pages: 200-665-ms answers in a 20-robot soak)."""
    code = ("import gc; from swarm.fleet.zygote import load; before = gc.get_freeze_count(); "
            "load(('json',)); print(before, gc.get_freeze_count())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = (int(x) for x in out.stdout.split())
    assert before == 0 and after > 10_000
