"""The bus's floor under a fleet's control loop: trivial processes that answer each put at once.

`swarm bench echo` (swarm/fleet/echo.py) starts a router and N echo processes, then, every
period, puts one payload of a perception's size on each process's key, one after the other, as
the world puts the perceptions of a tick, and times every answer from the moment before the
first put, as the world times the commands (world/process.py). An echo process does what a robot
process does with a perception, minus the robot: a Zenoh callback hands the payload to the main
thread through a queue (swarm/bus/node.py `subscribe_queue`), and the main thread puts it back.

Both sides put with reliable, express (unbatched) publishers, the quickest Zenoh offers (a
realtime fleet's lossy ones measured no different, README "Performance").

So the latencies are what the bus, the processes' wake-ups and the 2 cores' scheduling cost
before any robot computes anything: the soak's latency (`swarm bench soak`) minus this is the
robots' own share.
"""

from __future__ import annotations

import queue
import threading
import time

import zenoh

from swarm.bus.session import SessionSpec, open_session


def keys(fleet: str, index: int) -> tuple[str, str, str]:
    """(key the driver puts on, key the echo answers on, key it says it is ready on) of echo
    process `index` (the echo bench's keys, spelled here only)."""
    return f"{fleet}/echo/{index}/in", f"{fleet}/echo/{index}/out", f"{fleet}/echo/{index}/ready"


def serve(spec: SessionSpec, fleet: str, index: int, stop: threading.Event) -> None:
    """Answer every payload on the process's key with the same bytes until `stop` is set."""
    session = open_session(spec)
    inbox, outbox, ready_key = keys(fleet, index)
    q: queue.SimpleQueue = queue.SimpleQueue()
    pub = session.declare_publisher(outbox, congestion_control=zenoh.CongestionControl.BLOCK,
                                    reliability=zenoh.Reliability.RELIABLE, express=True)
    sub = session.declare_subscriber(inbox, lambda s: q.put(s.payload.to_bytes()))
    ready = session.declare_publisher(ready_key)
    answered = False
    try:
        while not stop.is_set():
            try:
                payload = q.get(timeout=0.2)
            except queue.Empty:
                if not answered:
                    ready.put(b"1")  # until the first payload comes (the driver ignores repeats)
                continue
            pub.put(payload)
            answered = True
    finally:
        del sub
        session.close()


def main(argv: list[str] | None = None) -> None:
    """`python -m swarm.bus.echo --connect ENDPOINT --fleet NAME --index I`; ends on SIGTERM."""
    import argparse
    import signal

    from swarm.bus.session import client_spec

    ap = argparse.ArgumentParser(prog="python -m swarm.bus.echo")
    ap.add_argument("--connect", required=True)
    ap.add_argument("--fleet", required=True)
    ap.add_argument("--index", type=int, required=True)
    args = ap.parse_args(argv)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    serve(client_spec(args.connect, connect_timeout=10.0), args.fleet, args.index, stop)


class Driver:
    """The world's side: puts a tick's payloads on every echo's key and times the answers."""

    def __init__(self, spec: SessionSpec, fleet: str, n: int, payload_bytes: int) -> None:
        self.session = open_session(spec)
        self.n = n
        self.payload = bytes(payload_bytes)
        self._lock = threading.Lock()
        self._sent = 0.0
        self._tick = -1
        self.latencies: list[float] = []
        """Seconds from the tick's first put to each answer of that tick."""
        self.last: list[float] = []
        """Per tick, the seconds to its last answer (ticks where every process answered)."""
        self._answers = 0
        self._ticks_late = 0
        self._ready: set[int] = set()
        self._pubs = []
        self._subs = []
        for i in range(n):
            inbox, outbox, ready_key = keys(fleet, i)
            self._pubs.append(self.session.declare_publisher(
                inbox, congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE, express=True))
            self._subs.append(self.session.declare_subscriber(outbox, self._answer))
            self._subs.append(self.session.declare_subscriber(
                ready_key, lambda s, i=i: self._ready.add(i)))

    @property
    def ready(self) -> int:
        """How many echo processes have said they are listening."""
        return len(self._ready)

    def wait_ready(self, timeout: float) -> bool:
        """True once every echo process has said it is listening."""
        end = time.monotonic() + timeout
        while len(self._ready) < self.n:
            if time.monotonic() > end:
                return False
            time.sleep(0.05)
        return True

    def _answer(self, sample: zenoh.Sample) -> None:
        now = time.monotonic()
        tick = int.from_bytes(sample.payload.to_bytes()[:4], "little")
        with self._lock:
            if tick != self._tick:  # an answer to an earlier tick: it missed its period
                self._ticks_late += 1
                return
            self.latencies.append(now - self._sent)
            self._answers += 1
            if self._answers == self.n:
                self.last.append(now - self._sent)

    def run(self, seconds: float, period: float) -> None:
        """Put a tick every `period` wall seconds for `seconds`."""
        start = time.monotonic()
        k = 0
        while (t := start + k * period) < start + seconds:
            time.sleep(max(0.0, t - time.monotonic()))
            body = k.to_bytes(4, "little") + self.payload[4:]
            with self._lock:
                self._tick, self._answers, self._sent = k, 0, time.monotonic()
            for pub in self._pubs:
                pub.put(body)
            k += 1
        time.sleep(period)
        with self._lock:
            self._tick = -1

    @property
    def stale(self) -> int:
        """Answers that came after the next tick had gone out."""
        return self._ticks_late

    def close(self) -> None:
        self._subs.clear()
        self._pubs.clear()
        self.session.close()


if __name__ == "__main__":
    main()
