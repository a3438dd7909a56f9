"""`swarm up`: the embedded router, the world and one process per robot, supervised.

The router is the eclipse-zenoh package's own (mode "router"), so one machine needs nothing but
pip. It runs as a supervised child process (`swarm router`), and the supervisor is a client of it
like the world and the robots: so a router that dies (SIGKILL) is restarted on the same endpoint,
and every session, the supervisor's included, reconnects by itself (zenoh clients retry their
connect endpoints and declare their subscribers and liveliness tokens again, about a second
after the router is back; NOTES.md). What was published while it was down is lost: the world sees
its robots leave and come back (robot_lost / robot_joined), late commands in lockstep, and the
supervisor records the router's restart as an event. (Until issue 8 the supervisor's own session
was the router, one process fewer, but a dead router then took the supervisor with it.)
It records every world event to `events.jsonl`, restarts
robots that die (per `restart` / `restart_limit`), shows a live table, stops everything at the
end, on Ctrl-C or when the wall-clock limit is hit, and writes `summary.json`.

A death is noticed by polling the child (every 50 ms) and by its liveliness token going away
(milliseconds after a SIGKILL, NOTES.md); the restart is written to `events.jsonl` with the
exit code.

In parts: what is started (argv, environment, credentials) is a plan (swarm/fleet/plan.py), what
is written to the run directory a recorder's (swarm/fleet/recorder.py), and whether a child
that exits is restarted, given up or fails the run a restart policy's (swarm/fleet/restart.py),
all three tested without processes; `Supervisor.run` is the loop that polls and acts.
"""

from __future__ import annotations

import logging
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from swarm.bus.node import Node
from swarm.bus.security import Credentials, write_credentials
from swarm.bus.session import free_tcp_endpoint
from swarm.config import Scenario
from swarm.errors import BusError, ConfigError
from swarm.fleet.plan import FleetPlan, plan_fleet
from swarm.fleet.recorder import Recorder
from swarm.fleet.restart import RESTART, RestartPolicy, exit_status, wall_limit_reached, world_code_fails_run
from swarm.fleet.spawn import THREAD_ENV, Child
from swarm.fleet.summary import build_summary
from swarm.protocol import RobotStatus, Truth, WorldEvent

log = logging.getLogger(__name__)

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"


@dataclass
class RobotView:
    """What the supervisor knows of one robot, for the live table and the summary."""

    id: str
    alive: bool = False
    deliveries: int = 0
    controller: str = ""
    state: str = "starting"
    led: float = 0.0
    ticks_per_s: float = 0.0
    late: int = 0
    restarts: int = 0
    dropped: int = 0
    failed: bool = False
    imitation: str = ""
    """"attempts / traces / imported interactions" of a robot that imitates (§8), else empty."""
    _tick: int = -1
    _wall: float = 0.0
    late_since: float | None = None
    """Monotonic time its current run of late ticks began (None: not late)."""
    last_late_tick: int = -10
    seen_tick: int = 0
    """Newest tick of its status (what it has perceived), for a world's resume."""
    hangs: int = 0


def imitation_cell(extra: dict[str, float]) -> str:
    """"attempts / traces / imported interactions" from a status' extra, "" if it does not imitate."""
    if "imitation_attempts" not in extra:
        return ""
    return "/".join(str(int(extra.get(k, 0))) for k in
                    ("imitation_attempts", "imitation_traces", "imitation_interactions"))


ROUTER_START_TIMEOUT = 20.0
"""Wall seconds the router process has to start listening."""


def _host_port(listen: str) -> tuple[str, int] | None:
    proto, _, addr = listen.partition("/")
    host, _, port = addr.rpartition(":")
    if proto not in ("tcp", "tls") or not port.isdigit():
        return None
    return host.strip("[]") or "0.0.0.0", int(port)


def check_listen_free(listen: str) -> None:
    """BusError in one line when a tcp endpoint's port is taken (another router running?)."""
    import socket

    hp = _host_port(listen)
    if hp is None:
        return
    with socket.socket(socket.AF_INET6 if ":" in hp[0] else socket.AF_INET) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # TIME_WAIT from the last run is free
        try:
            s.bind(hp)
        except OSError:
            raise BusError(f"cannot listen on {listen}: address already in use "
                           "(another router running? pick another --listen port)") from None


ROUTER_READY = "router listening on"
"""What `swarm router` prints once its session is open (its listeners bound)."""


def router_ready_lines(router: Child) -> int:
    """How many times the router child's log says it is listening (restarts append)."""
    if not router.log_path.exists():
        return 0
    return router.log_path.read_text(errors="replace").count(ROUTER_READY)


def wait_listening(listen: str, router: Child, timeout: float, ready_before: int = 0) -> None:
    """Block until *this* router child says it listens (one more "router listening on" line in
    its log than `ready_before`) and `listen` accepts connections; BusError if it exits or does
    not within `timeout` (its log's last line says why). A port that accepts connections is not
    enough: another fleet's router may hold it."""
    import socket

    hp = _host_port(listen)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        code = router.poll()
        if code is not None:
            last = router.log_path.read_text().strip().splitlines()[-1:] if router.log_path.exists() else []
            raise BusError(f"the router on {listen} exited with code {code}: "
                           f"{last[0] if last else 'no output'}")
        if router_ready_lines(router) <= ready_before:
            time.sleep(0.05)
            continue
        if hp is None:
            return  # not tcp: no port to probe
        host = "127.0.0.1" if hp[0] in ("0.0.0.0", "") else ("::1" if hp[0] == "::" else hp[0])
        try:
            with socket.create_connection((host, hp[1]), timeout=0.5):
                return
        except OSError:
            time.sleep(0.05)
    raise BusError(f"the router did not listen on {listen} within {timeout:g} s (see {router.log_path})")


def pick_listen(listen: str | None) -> str:
    """The router endpoint: as given, else 7447 on loopback when free, else a free port."""
    if listen:
        return listen
    import socket

    with socket.socket() as s:
        # like the router's own listener: a port in TIME_WAIT from the last run is free
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", 7447))
            return DEFAULT_LISTEN
        except OSError:
            return free_tcp_endpoint()


class Supervisor:
    """Runs one fleet to completion; `run()` returns the process exit code. What it starts is
    a `FleetPlan` (swarm/fleet/plan.py), what it writes a `Recorder`'s (swarm/fleet/recorder.py),
    and when it restarts a child a `RestartPolicy`'s (swarm/fleet/restart.py)."""

    def __init__(self, scenario: Scenario, run_dir: Path, *, seed: int,
                 sim_seconds: float | None = None, wall_seconds: float | None = None,
                 listen: str | None = None, on_update=None, episodes: int | None = None,
                 secure: bool = False, until_explored: bool = False,
                 spawn_robots: bool = False):
        self.sc = scenario
        self.spawn_robots = spawn_robots
        """Spawn every robot (`python -m swarm robot ...`) instead of forking them from a fork
        server that has imported the scientific stack once (swarm/fleet/zygote.py)."""
        self.zygote = None
        self.secure = secure or scenario.bus.security.enabled
        if self.secure and scenario.bus.zenoh_config:
            raise ConfigError("bus.security: secure mode writes its own zenoh configs; drop bus.zenoh_config")
        """Secure mode (swarm/bus/security.py): credentials per process, authentication, ACL."""
        self.run_dir = run_dir
        self.recorder = Recorder(run_dir)
        self.paths = self.recorder.paths
        self.seed = seed
        self.sim_seconds = sim_seconds
        self.wall_seconds = wall_seconds
        self.episodes = episodes
        self.until_explored = until_explored
        """The world's stop rule: every explorer has tried every object it can reach."""
        chosen = listen or (scenario.bus.listen[0] if scenario.bus.listen else None)
        self._auto_listen = chosen is None
        """The endpoint was picked here, so another one may be picked if it is taken."""
        self.listen = pick_listen(chosen)
        sec = scenario.bus.security
        self.tls = ({"certificate": sec.tls_certificate, "private_key": sec.tls_private_key,
                     "root_ca": sec.tls_root_ca} if self.secure and sec.tls_certificate else None)
        if self.tls and self.listen.startswith("tcp/"):
            self.listen = "tls/" + self.listen[4:]
        self.policy = RestartPolicy.of(scenario)
        self.plan: FleetPlan | None = None
        self.on_update = on_update
        self.views = {r: RobotView(r) for r in scenario.robot_ids}
        self.world_alive = False
        self.per_base: dict[str, int] = {}
        self.end: WorldEvent | None = None
        self.sim_t = 0.0
        self.tick = 0
        self.started_wall: float | None = None
        self.end_wall: float | None = None
        self._lock = threading.Lock()
        self._ended = threading.Event()
        self._publish_event = None  # the supervisor/events publisher, once the bus is open
        self.failures: list[str] = []
        self.restart_events: list[dict] = []
        self.wall_start = time.monotonic()

    # ------------------------------------------------------------ bus handlers

    def _on_event(self, _key: str, ev: WorldEvent) -> None:
        with self._lock:
            self.recorder.event(ev)
            self.tick, self.sim_t = ev.tick, ev.t
            v = self.views.get(ev.robot)
            if ev.kind == "delivered":
                self.per_base[ev.base] = self.per_base.get(ev.base, 0) + 1
                if v:
                    v.deliveries += 1
            elif ev.kind == "late" and v:
                v.late += 1
                if v.late_since is None or ev.tick > v.last_late_tick + 1:  # a new run of late ticks
                    v.late_since = time.monotonic()
                v.last_late_tick = ev.tick
            elif ev.kind in ("robot_lost", "robot_joined") and v:
                v.late_since = None  # the world stopped waiting on it (or starts afresh)
            elif ev.kind == "start":
                self.started_wall = time.monotonic()
            elif ev.kind == "end":
                self.end = ev
                self.end_wall = time.monotonic()
                self._ended.set()

    def _on_status(self, _key: str, st: RobotStatus) -> None:
        v = self.views.get(st.id)
        if v is None:
            return
        now = time.monotonic()
        with self._lock:
            self.recorder.status(st)
            if v._tick >= 0 and st.tick > v._tick and now > v._wall:
                v.ticks_per_s = (st.tick - v._tick) / (now - v._wall)
            v._tick, v._wall = st.tick, now
            v.late_since = None
            v.seen_tick = max(v.seen_tick, st.tick)
            v.controller, v.state, v.led, v.dropped = st.controller, st.state, st.led, st.dropped
            v.imitation = imitation_cell(st.extra)

    def _on_truth(self, _key: str, tr: Truth) -> None:
        with self._lock:
            self.recorder.truth(tr)
            self.tick, self.sim_t = max(self.tick, tr.tick), max(self.sim_t, tr.t)

    def _on_alive(self, role: str, ident: str, present: bool) -> None:
        with self._lock:
            if role == "world":
                self.world_alive = present
            elif ident in self.views:
                self.views[ident].alive = present

    def wall_now(self) -> float:
        """Wall seconds since the world started (0 before)."""
        if self.started_wall is None:
            return 0.0
        return (self.end_wall or time.monotonic()) - self.started_wall

    # ------------------------------------------------------------------ running

    def run(self) -> int:
        """Run the fleet to its end; the exit code (0, 1 on a failure, 130/143 on a signal)."""
        self.recorder.make_dirs()
        # The router first: if it cannot open (port in use), nothing of a run is left behind
        # and the same --run-dir can be used again.
        check_listen_free(self.listen)
        self._start_zygote()
        try:
            return self._run()
        finally:
            if self.zygote is not None:
                self.zygote.close()

    def _start_zygote(self) -> None:
        """The fork server for the robots (it imports while the router and world start)."""
        from swarm.fleet.zygote import Zygote, become_subreaper

        if self.spawn_robots or not self.sc.robot_ids or not become_subreaper():
            return
        self.zygote = Zygote(self.recorder.paths.log("zygote"), THREAD_ENV)

    def _run(self) -> int:
        creds = (write_credentials(self.run_dir, self.sc.bus.fleet, list(self.sc.robot_ids), self.tls)
                 if self.secure else None)
        router = self._start_router(creds)
        node = self._open_session(router)
        self.recorder.open(self.sc, self.seed)
        self._subscribe(node)
        world = self.plan.world.child()
        robots = {r: p.child() for r, p in self.plan.robots.items()}
        for c in robots.values():
            c.zygote = self.zygote
        children = [router, world, *robots.values()]
        signalled: int | None = None
        restore = _signals_raise_interrupt()
        try:
            for c in children[1:]:  # the router is already running
                c.start()
            self.recorder.processes(children)
            while not self._ended.is_set() and self._poll(router, world, robots, children):
                pass
        except Interrupted as e:
            signalled = e.signum
            self._interrupted(world)
        finally:
            world_code = self._stop_all(node, router, world, robots)
        interrupted = signalled is not None
        if world_code_fails_run(world_code, self.failures, interrupted):
            self.failures.append(f"world exited with code {world_code} (see {world.log_path})")
        self.summary = build_summary(self, children, interrupted)
        self.recorder.summary(self.summary)
        restore()
        return exit_status(signalled, self.failures)

    def _poll(self, router: Child, world: Child, robots: dict[str, Child], children: list[Child]) -> bool:
        """One round of the loop: the wall-clock limit, the world, the router, the robots;
        False when the run has failed."""
        if wall_limit_reached(self.started_wall, time.monotonic(), self.wall_seconds):
            world.terminate()  # the world finishes its tick and sends `end`
        code = world.poll()
        if code is not None and not self._ended.wait(1.0):
            if self.policy.world.after_exit(world.restarts, world.terminated) == RESTART:
                self._restart_world(world, code, children)
                return True
            self.failures.append(f"world exited with code {code} before the end "
                                 f"(see {world.log_path})")
            return False
        if router.poll() is not None and not self._ended.is_set():
            self._restart_router(router, children)
        for rid, c in robots.items():
            self._check_robot(rid, c, children)
        if self.on_update:
            self.on_update(self)
        self._ended.wait(0.05)
        return True

    def _interrupted(self, world: Child) -> None:
        """Ctrl-C or SIGTERM: let the world finish its tick and send `end`."""
        _ignore_signals()  # a second Ctrl-C must not cut the clean-up short
        world.terminate()
        if world.poll() is None:
            self._ended.wait(10.0)

    def _stop_all(self, node: Node, router: Child, world: Child, robots: dict[str, Child]) -> int | None:
        """Stop every process and close the bus and the files; the world's exit code."""
        for c in robots.values():  # all at once, then wait for each
            c.terminate()
        for c in robots.values():
            c.stop(timeout=3.0)
        # after `end` the world exits by itself; a SIGTERM during its interpreter's
        # teardown would kill it with the default action, so give it time first
        world_code = world.stop(timeout=15.0, grace=10.0 if self._ended.is_set() else 0.0)
        self._publish_event = None
        node.close()
        router.stop(timeout=3.0)
        self.recorder.close()
        return world_code

    def _start_router(self, creds: Credentials | None) -> Child:
        """Plan the fleet, start the router child and wait until it listens. With a picked
        endpoint, one that another process took between the check and the bind (two fleets
        starting at once) is replaced by a free port, up to three times (the fleet planned
        again); a given endpoint is used as it is."""
        for attempt in range(4):
            self.plan = plan_fleet(self.sc, self.run_dir, listen=self.listen, seed=self.seed,
                                   sim_seconds=self.sim_seconds, episodes=self.episodes,
                                   until_explored=self.until_explored, creds=creds)
            router = self.plan.router.child()
            ready = router_ready_lines(router)
            router.start()
            try:
                wait_listening(self.listen, router, ROUTER_START_TIMEOUT, ready)
                return router
            except BusError as e:
                router.stop(timeout=3.0)
                if not (self._auto_listen and "address already in use" in str(e) and attempt < 3):
                    raise
            proto = self.listen.partition("/")[0]
            self.listen = f"{proto}/{free_tcp_endpoint().partition('/')[2]}"
            log.warning("the router's port was taken meanwhile; using %s", self.listen)
        raise AssertionError("unreachable")

    def _open_session(self, router: Child) -> Node:
        """The supervisor's own session on the router (the router stopped if it cannot open)."""
        try:
            node = Node(self.plan.session, self.sc.bus.fleet)
        except BaseException:
            router.stop(timeout=3.0)
            raise
        self.router = router
        return node

    def _subscribe(self, node: Node) -> None:
        """Events, statuses, truth and liveliness in; the supervisor's own events out."""
        keys = node.keys
        node.subscribe(keys.events(), WorldEvent, self._on_event)
        node.subscribe(keys.all_status(), RobotStatus, self._on_status)
        node.subscribe(keys.truth(), Truth, self._on_truth)
        node.watch_alive(keys.all_alive(), self._on_alive)
        self._publish_event = node.publisher(keys.supervisor_events(), lossless=False).put
        node.declare_alive("supervisor", "up")

    def _own_event(self, ev: WorldEvent) -> None:
        """An event the supervisor made (under the lock): into events.jsonl, and onto
        supervisor/events for the monitors (a lost one is only lost to them)."""
        self.recorder.event(ev)
        if self._publish_event is not None:
            try:
                self._publish_event(ev)
            except Exception as e:  # the bus may be down (a router restart): the file has it
                log.debug("supervisor event not published: %s", e)

    def _record_restart(self, child: Child, rid: str, code: int) -> None:
        ev = WorldEvent("restart", self.tick, self.sim_t, robot=rid, wall=time.time(),
                        detail={"exit_code": float(code), "restarts": float(child.restarts)})
        with self._lock:
            self._own_event(ev)
            self.views[rid].restarts = child.restarts

    def _restart_router(self, router: Child, children: list[Child]) -> None:
        """The router died: start it again on the same endpoint; the sessions reconnect."""
        code = router.poll()
        router.exit_codes.append(code)
        if self.policy.router.after_exit(router.restarts) != RESTART:
            self.failures.append(f"router exited with code {code} {router.restarts + 1} times "
                                 f"(see {router.log_path})")
            self._ended.set()
            return
        router.restarts += 1
        log.warning("router exited with code %s; restarting it on %s (%d)", code, self.listen,
                    router.restarts)
        router.start()
        ev = WorldEvent("restart", self.tick, self.sim_t, robot="", wall=time.time(),
                        detail={"exit_code": float(code), "restarts": float(router.restarts), "router": 1.0})
        with self._lock:
            self._own_event(ev)
        self.recorder.processes(children)

    def _restart_world(self, world: Child, code: int, children: list[Child]) -> None:
        """The world died before the end: start it again from its last snapshot, with the clock
        after every tick anyone can have seen (`RestartPolicy.resume_tick`)."""
        world.exit_codes.append(code)
        world.restarts += 1
        with self._lock:
            resume = self.policy.resume_tick([self.tick, *(v.seen_tick for v in self.views.values())])
            for v in self.views.values():
                v.late_since = None
        log.warning("world exited with code %s; restarting it from its snapshot at tick %d (%d)",
                    code, resume, world.restarts)
        world.argv = [*self.plan.world.argv, "--resume-tick", str(resume)]
        world.start()
        ev = WorldEvent("restart", self.tick, self.sim_t, robot="", wall=time.time(),
                        detail={"exit_code": float(code), "restarts": float(world.restarts),
                                "world": 1.0, "resume_tick": float(resume)})
        with self._lock:
            self._own_event(ev)
        self.recorder.processes(children)

    def _record_hang(self, child: Child, rid: str, late_for: float) -> None:
        log.warning("robot %s late for %.1f s without a status: hung; killing it", rid, late_for)
        ev = WorldEvent("hung", self.tick, self.sim_t, robot=rid, wall=time.time(),
                        detail={"late_seconds": round(late_for, 3), "pid": float(child.pid or -1)})
        with self._lock:
            self._own_event(ev)
            v = self.views[rid]
            v.hangs += 1
            v.late_since = None

    def _check_robot(self, rid: str, c: Child, children: list[Child]) -> None:
        """A robot that exited, or is hung (then killed), is restarted or given up."""
        v = self.views[rid]
        if v.failed:  # given up: its process stays down
            return
        rule = self.policy.robots[rid]
        code = c.poll()
        if code is None:
            with self._lock:  # status and events arrive on other threads
                late_for = rule.hung_for(v.late_since, v.last_late_tick, self.tick, time.monotonic())
            if late_for is None:
                return
            self._record_hang(c, rid, late_for)
            code = c.kill()
        c.exit_codes.append(code)
        if rule.after_exit(c.restarts) == RESTART:
            c.restarts += 1
            log.warning("robot %s exited with code %s; restarting (%d)", rid, code, c.restarts)
            c.argv = _with_restarts(c.argv, c.restarts)
            c.start()
            self._record_restart(c, rid, code)
            self.recorder.processes(children)
        else:
            v.failed = True
            v.state = "failed"
            self.failures.append(f"robot {rid} exited with code {code} (see {c.log_path})")


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the supervisor."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _signals_raise_interrupt():
    """SIGINT and SIGTERM raise Interrupted in the main thread; returns a function that restores
    the previous handlers. Does nothing outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, frame):
        raise Interrupted(signum)

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}

    def restore() -> None:
        for sig, h in old.items():
            signal.signal(sig, h)

    return restore


def _ignore_signals() -> None:
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


def _with_restarts(argv: list[str], n: int) -> list[str]:
    """The robot's argv with `--restarts n` (so its status reports how often it was restarted)."""
    if "--restarts" in argv:
        i = argv.index("--restarts")
        return [*argv[:i], "--restarts", str(n), *argv[i + 2:]]
    return [*argv, "--restarts", str(n)]
