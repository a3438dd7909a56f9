"""The supervisor's parts (swarm/fleet/plan.py, recorder.py, restart.py) without processes: what a
fleet starts, whether a child that exits is restarted, given up or fails the run, and the
supervisor's loop acting on them with stand-in children."""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from swarm import config as cfgmod
from swarm.bus.security import Credentials
from swarm.fleet.plan import SESSION_CONNECT_TIMEOUT, plan_fleet
from swarm.fleet.restart import (
    FAIL_RUN,
    GIVE_UP,
    RESTART,
    ROUTER_RESTARTS,
    RestartPolicy,
    RestartRule,
    exit_status,
    wall_limit_reached,
    world_code_fails_run,
)
from swarm.fleet.spawn import THREAD_ENV
from swarm.fleet.supervisor import Supervisor
from swarm.rundir import RunDir, read_jsonl

ROOT = Path(__file__).resolve().parents[2]
LISTEN = "tcp/127.0.0.1:7999"
PY = [sys.executable, "-m", "swarm"]


@pytest.fixture(scope="module")
def ctf1():
    return cfgmod.load(ROOT / "configs" / "ctf1.toml")


@pytest.fixture(scope="module")
def two(ctf1):
    r1 = ctf1.robots[0]
    return dataclasses.replace(ctf1, robots=(r1, dataclasses.replace(r1, id="r2", position=(1.0, -1.0))))


def _with_bus(sc, **kw):
    return dataclasses.replace(sc, bus=dataclasses.replace(sc.bus, **kw))


def _with_robot(sc, rid, **kw):
    return dataclasses.replace(sc, robots=tuple(dataclasses.replace(r, **kw) if r.id == rid else r
                                                for r in sc.robots))


# ------------------------------------------------------------------ the plan


def test_the_plan_of_a_plain_fleet(two, tmp_path):
    rd = tmp_path / "run"
    plan = plan_fleet(two, rd, listen=LISTEN, seed=7)
    cfg = str(RunDir(rd).config)
    common = ["--connect", LISTEN, "--seed", "7", "--run-dir", str(rd)]
    assert plan.router.argv == (*PY, "router", "--listen", LISTEN)
    assert plan.world.argv == (*PY, "world", cfg, *common)
    assert plan.robots["r1"].argv == (*PY, "robot", cfg, "--id", "r1", *common)
    assert list(plan.robots) == ["r1", "r2"]
    assert [p.name for p in plan.processes()] == ["router", "world", "r1", "r2"]
    assert [p.log for p in plan.processes()] == [RunDir(rd).log(n) for n in
                                                 ("router", "world", "robot-r1", "robot-r2")]
    assert all(p.env == THREAD_ENV and p.credentials is None for p in plan.processes())
    assert plan.connect == LISTEN
    s = plan.session
    assert (s.mode, s.connect, s.config_file, s.multicast_scouting, s.connect_timeout) == (
        "client", (LISTEN,), None, False, SESSION_CONNECT_TIMEOUT)
    assert not rd.exists()  # pure: nothing written


def test_robots_connect_to_loopback_when_the_router_listens_everywhere(ctf1, tmp_path):
    plan = plan_fleet(ctf1, tmp_path, listen="tcp/0.0.0.0:7448", seed=1)
    assert plan.router.argv[-1] == "tcp/0.0.0.0:7448"
    assert plan.connect == "tcp/127.0.0.1:7448" == plan.world.argv[plan.world.argv.index("--connect") + 1]
    assert plan.session.connect == ("tcp/127.0.0.1:7448",)


def test_the_zenoh_config_and_multicast_go_to_the_router_and_the_supervisor_only(ctf1, tmp_path):
    sc = _with_bus(ctf1, multicast_scouting=True, zenoh_config="/etc/z.json5")
    plan = plan_fleet(sc, tmp_path, listen=LISTEN, seed=1)
    assert plan.router.argv[len(PY):] == ("router", "--listen", LISTEN, "--multicast",
                                          "--zenoh-config", "/etc/z.json5")
    assert "--zenoh-config" not in plan.world.argv and "--zenoh-config" not in plan.robots["r1"].argv
    assert plan.session.config_file == "/etc/z.json5" and plan.session.multicast_scouting


def test_in_secure_mode_every_process_gets_its_own_credentials(two, tmp_path):
    d = tmp_path / "secrets"
    control = {u: d / f"{u}.json5" for u in ("world", "supervisor", "monitor")}
    creds = Credentials(d, d / "router.json5", control, {r: d / f"robot-{r}.json5" for r in ("r1", "r2")})
    plan = plan_fleet(two, tmp_path, listen="tls/127.0.0.1:7999", seed=1, creds=creds)
    assert plan.router.argv[-2:] == ("--zenoh-config", str(d / "router.json5"))
    assert plan.world.argv[-2:] == ("--zenoh-config", str(d / "world.json5"))
    for r in ("r1", "r2"):
        assert plan.robots[r].argv[-2:] == ("--zenoh-config", str(d / f"robot-{r}.json5"))
        assert plan.robots[r].credentials == d / f"robot-{r}.json5"
    assert plan.router.credentials == d / "router.json5" and plan.world.credentials == d / "world.json5"
    assert plan.session.config_file == str(d / "supervisor.json5")
    assert plan.session.connect == ("tls/127.0.0.1:7999",)


def test_the_worlds_stop_rules_follow_its_credentials_in_order(ctf1, tmp_path):
    plan = plan_fleet(ctf1, tmp_path, listen=LISTEN, seed=1, sim_seconds=90.0, episodes=3,
                      until_explored=True)
    tail = plan.world.argv[plan.world.argv.index("--run-dir") + 2:]
    assert tail == ("--sim-seconds", "90.0", "--episodes", "3", "--until-explored")
    assert "--sim-seconds" not in plan.robots["r1"].argv


def test_a_planned_child_is_not_started_and_owns_its_argv(ctf1, tmp_path):
    plan = plan_fleet(ctf1, tmp_path, listen=LISTEN, seed=1)
    c = plan.world.child()
    assert (c.name, c.argv, c.log_path, c.env, c.pid, c.terminated) == (
        "world", list(plan.world.argv), plan.world.log, THREAD_ENV, None, False)
    c.argv.append("--resume-tick")
    c.env["X"] = "1"
    assert "--resume-tick" not in plan.world.argv and "X" not in plan.world.env


# ------------------------------------------------------------------ the restart policy


def test_the_policy_reads_the_scenario(ctf1):
    sc = _with_robot(ctf1, "r1", restart="never", restart_limit=2, hang_limit=4.5)
    p = RestartPolicy.of(sc)
    assert p.robots == {"r1": RestartRule(False, 2, GIVE_UP, 4.5)}
    assert p.world == RestartRule(True, sc.world.restart_limit, FAIL_RUN)
    assert p.router == RestartRule(True, ROUTER_RESTARTS, FAIL_RUN)
    assert p.truth_every == sc.world.truth_every
    d = RestartPolicy.of(ctf1).robots["r1"]
    r1 = ctf1.robot("r1")
    assert d == RestartRule(r1.restart == "always", r1.restart_limit, GIVE_UP, r1.hang_limit)


ROBOT = RestartRule(True, 2, GIVE_UP, 10.0)


@pytest.mark.parametrize(("rule", "restarts", "expected"), [
    (ROBOT, 0, RESTART),                                    # restart = "always", under the limit
    (ROBOT, 1, RESTART),
    (ROBOT, 2, GIVE_UP),                                    # at the limit
    (ROBOT, 7, GIVE_UP),
    (RestartRule(False, 2, GIVE_UP, 10.0), 0, GIVE_UP),     # restart = "never"
    (RestartRule(True, 0, GIVE_UP, 10.0), 0, GIVE_UP),      # restart_limit = 0
])
def test_a_robot_that_exits_is_restarted_up_to_its_limit_then_given_up(rule, restarts, expected):
    assert rule.after_exit(restarts) == expected


@pytest.mark.parametrize(("late_since", "last_late", "tick", "now", "expected"), [
    (None, -10, 50, 100.0, None),    # not late
    (50.0, 40, 50, 100.0, None),     # late once, but the world has gone on without it since
    (95.0, 50, 50, 100.0, None),     # late on the newest tick, for less than hang_limit
    (90.0, 49, 50, 100.0, None),     # ... for exactly hang_limit: not yet
    (89.0, 49, 50, 100.0, 11.0),     # ... for more: hung (late on the tick before the newest)
    (80.0, 50, 50, 100.0, 20.0),     # ... late on the newest tick itself
])
def test_a_robot_is_hung_when_late_up_to_the_newest_tick_for_more_than_hang_limit(
        late_since, last_late, tick, now, expected):
    assert ROBOT.hung_for(late_since, last_late, tick, now) == expected


def test_a_rule_without_a_hang_limit_never_finds_a_hang():
    assert RestartRule(True, 3, FAIL_RUN).hung_for(0.0, 5, 5, 1e9) is None


WORLD = RestartRule(True, 3, FAIL_RUN)


@pytest.mark.parametrize(("rule", "restarts", "terminated", "expected"), [
    (WORLD, 0, False, RESTART),                        # died before the end: from its snapshot
    (WORLD, 2, False, RESTART),
    (WORLD, 3, False, FAIL_RUN),                       # world.restart_limit reached
    (WORLD, 0, True, FAIL_RUN),                        # it was told to stop (wall limit), sent no end
    (RestartRule(True, 0, FAIL_RUN), 0, False, FAIL_RUN),  # world.restart_limit = 0
])
def test_a_world_that_exits_before_the_end_is_restarted_or_fails_the_run(rule, restarts, terminated,
                                                                           expected):
    assert rule.after_exit(restarts, terminated) == expected


def test_the_router_is_restarted_five_times_then_fails_the_run():
    rule = RestartPolicy.of(cfgmod.load(ROOT / "configs" / "ctf1.toml")).router
    assert [rule.after_exit(n) for n in range(ROUTER_RESTARTS + 2)] == [RESTART] * 5 + [FAIL_RUN] * 2


def test_a_restarted_world_resumes_after_every_tick_anyone_saw():
    p = RestartPolicy(WORLD, {}, truth_every=10)
    assert p.resume_tick([120, 118, 125]) == 136
    assert p.resume_tick([0]) == 11


@pytest.mark.parametrize(("started", "now", "wall", "expected"), [
    (None, 100.0, 5.0, False),   # the world has not started
    (10.0, 100.0, None, False),  # no wall-clock limit
    (10.0, 14.9, 5.0, False),
    (10.0, 15.0, 5.0, True),
    (10.0, 99.0, 5.0, True),
])
def test_the_wall_clock_limit(started, now, wall, expected):
    assert wall_limit_reached(started, now, wall) is expected


@pytest.mark.parametrize(("code", "failures", "interrupted", "expected"), [
    (0, [], False, False),
    (None, [], False, False),
    (1, [], False, True),
    (-9, [], False, True),
    (1, ["robot r1 exited"], False, False),  # the run failed already, for that reason
    (143, [], True, False),                  # Ctrl-C / SIGTERM: the signal is the exit code
])
def test_the_worlds_exit_code_at_the_end(code, failures, interrupted, expected):
    assert world_code_fails_run(code, failures, interrupted) is expected


def test_the_supervisors_exit_code():
    assert exit_status(None, []) == 0
    assert exit_status(None, ["x"]) == 1
    assert exit_status(2, []) == 130 and exit_status(15, ["x"]) == 143


# ------------------------------------------------------------------ the loop, with stand-ins


@dataclass
class FakeChild:
    """What the supervisor uses of a Child, with no process: `code` is what poll() returns."""

    name: str
    argv: list[str] = field(default_factory=list)
    code: int | None = None
    restarts: int = 0
    terminated: bool = False
    exit_codes: list[int] = field(default_factory=list)
    started: int = 0
    killed: int = 0
    polls: int = 0
    log_path: Path = Path("x.log")
    pid: int | None = 4242

    def poll(self):
        self.polls += 1
        return self.code

    def start(self):
        self.started += 1
        self.code = None
        self.terminated = False

    def terminate(self):
        self.terminated = True

    def kill(self):
        self.killed += 1
        self.code = -9
        return -9


def _supervisor(sc, tmp_path) -> Supervisor:
    sup = Supervisor(sc, tmp_path, seed=1, listen=LISTEN)
    sup.recorder.make_dirs()
    sup.recorder.open(sc, 1)
    sup.plan = plan_fleet(sc, tmp_path, listen=LISTEN, seed=1)
    return sup


def _events(tmp_path) -> list[tuple[str, str]]:
    return [(e["kind"], e["robot"]) for e in read_jsonl(RunDir(tmp_path).events)]


def test_a_hung_robot_is_killed_and_restarted_then_given_up_past_its_limit(ctf1, tmp_path):
    sc = _with_robot(ctf1, "r1", restart_limit=1, hang_limit=1.0)
    sup = _supervisor(sc, tmp_path)
    c = FakeChild("r1", ["swarm", "robot"])
    v = sup.views["r1"]
    sup._check_robot("r1", c, [c])  # running, not late
    assert (c.killed, c.started) == (0, 0)
    sup.tick, v.late_since, v.last_late_tick = 40, 0.0, 40  # late since long ago, up to now
    sup._check_robot("r1", c, [c])
    assert (c.killed, c.started, c.restarts, c.exit_codes) == (1, 1, 1, [-9])
    assert c.argv == ["swarm", "robot", "--restarts", "1"] and v.hangs == 1 and v.restarts == 1
    assert _events(tmp_path) == [("hung", "r1"), ("restart", "r1")]
    assert json.loads(RunDir(tmp_path).processes.read_text())["r1"]["restarts"] == 1
    c.code = 3  # exits again: past restart_limit
    sup._check_robot("r1", c, [c])
    assert v.failed and v.state == "failed" and c.started == 1
    assert sup.failures == ["robot r1 exited with code 3 (see x.log)"]
    polls = c.polls
    sup._check_robot("r1", c, [c])  # given up: not looked at again
    assert c.polls == polls and len(sup.failures) == 1 and c.exit_codes == [-9, 3]
    sup.recorder.close()


def test_a_robot_that_may_not_restart_is_given_up_at_once(ctf1, tmp_path):
    sup = _supervisor(_with_robot(ctf1, "r1", restart="never"), tmp_path)
    c = FakeChild("r1", code=1)
    sup._check_robot("r1", c, [c])
    assert sup.views["r1"].failed and c.started == 0 and sup.failures
    sup.recorder.close()


def test_the_loop_restarts_the_world_from_its_snapshot_then_fails_the_run(ctf1, tmp_path):
    sc = dataclasses.replace(ctf1, world=dataclasses.replace(ctf1.world, restart_limit=1))
    sup = _supervisor(sc, tmp_path)
    router, world = FakeChild("router"), FakeChild("world", list(sup.plan.world.argv), code=-9)
    sup.tick = 100
    sup.views["r1"].seen_tick = 104
    assert sup._poll(router, world, {}, [router, world]) is True
    resume = 104 + sc.world.truth_every + 1
    assert world.argv == [*sup.plan.world.argv, "--resume-tick", str(resume)]
    assert (world.started, world.restarts, world.exit_codes) == (1, 1, [-9])
    ev = read_jsonl(RunDir(tmp_path).events)[-1]
    assert ev["kind"] == "restart" and ev["detail"]["resume_tick"] == resume
    world.code = -9
    assert sup._poll(router, world, {}, [router, world]) is False
    assert world.started == 1 and sup.failures == [f"world exited with code -9 before the end "
                                                   f"(see {world.log_path})"]
    sup.recorder.close()


def test_the_loop_does_not_restart_a_world_it_stopped_or_one_that_ended(ctf1, tmp_path):
    sup = _supervisor(ctf1, tmp_path)
    router, world = FakeChild("router"), FakeChild("world")
    sup.started_wall, sup.wall_seconds = 0.0, 5.0  # long past its wall-clock limit
    assert sup._poll(router, world, {}, [router, world]) is True and world.terminated
    world.code = 0
    assert sup._poll(router, world, {}, [router, world]) is False and world.started == 0
    sup.failures.clear()
    sup._ended.set()  # `end` came: the world's exit is the run's end
    assert sup._poll(router, world, {}, [router, world]) is True
    assert not sup.failures and world.started == 0
    sup.recorder.close()


def test_the_loop_restarts_the_router_five_times_then_ends_the_run(ctf1, tmp_path):
    sup = _supervisor(ctf1, tmp_path)
    router, world = FakeChild("router", code=-9), FakeChild("world")
    for n in range(1, ROUTER_RESTARTS + 1):
        sup._poll(router, world, {}, [router, world])
        assert (router.restarts, router.started) == (n, n)
        router.code = -9
    sup._poll(router, world, {}, [router, world])
    assert router.started == ROUTER_RESTARTS and sup._ended.is_set()
    assert sup.failures == [f"router exited with code -9 {ROUTER_RESTARTS + 1} times (see x.log)"]
    assert [k for k, _ in _events(tmp_path)] == ["restart"] * ROUTER_RESTARTS
    sup.recorder.close()
