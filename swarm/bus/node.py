"""A process's handle on the bus: typed publishers and subscribers over one Zenoh session.

Subscribers decode with `swarm.bus.codec`; a payload that fails validation is dropped, counted
per key and logged at most once per key per second, and never reaches the caller's handler.
An exception raised by a handler is logged with its traceback and counted, so a bug in one
message's handling cannot kill the Zenoh thread that delivers the next.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

from swarm.bus import codec
from swarm.bus.keys import Keys
from swarm.bus.session import SessionSpec, open_session
from swarm.errors import ProtocolError

log = logging.getLogger(__name__)


class DropCounter:
    """Counts dropped (malformed) messages per key; logs once per key per second."""

    def __init__(self, log_interval: float = 1.0):
        self._lock = threading.Lock()
        self.counts: dict[str, int] = {}
        self._last_log: dict[str, float] = {}
        self._interval = log_interval

    def add(self, key: str, reason: str) -> None:
        with self._lock:
            self.counts[key] = self.counts.get(key, 0) + 1
            now = time.monotonic()
            if now - self._last_log.get(key, -1e9) < self._interval:
                return
            self._last_log[key] = now
            n = self.counts[key]
        log.warning("dropped malformed message on %s (%d so far): %s", key, n, reason)

    @property
    def total(self) -> int:
        with self._lock:
            return sum(self.counts.values())


class Publisher:
    """Encodes and puts messages of one type on one key."""

    def __init__(self, pub: zenoh.Publisher):
        self._pub = pub

    def put(self, msg: Any) -> None:
        self._pub.put(codec.encode(msg))

    def put_raw(self, payload: bytes) -> None:
        """Put bytes as they are: a message encoded beforehand (`codec.encode`), or the
        malformed payloads of the tests."""
        self._pub.put(payload)


class Node:
    """One Zenoh session plus the fleet's keys and a drop counter."""

    def __init__(self, spec: SessionSpec, fleet: str):
        self.session = open_session(spec)
        self.keys = Keys(fleet)
        self.drops = DropCounter()
        self.handler_errors = 0
        self._held: list[Any] = []  # declared entities kept alive for the session's life

    # ------------------------------------------------------------------ publishing

    def publisher(self, key: str, *, lossless: bool) -> Publisher:
        """A publisher; lossless = reliable delivery with blocking congestion control."""
        if lossless:
            pub = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE, express=True)
        else:
            pub = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.DROP)
        self._held.append(pub)
        return Publisher(pub)

    # ----------------------------------------------------------------- subscribing

    def subscribe(self, key_expr: str, msg_type: type,
                  handler: Callable[[str, Any], None]) -> None:
        """Call handler(key, message) on a Zenoh thread for every valid message."""

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            try:
                msg = codec.decode(sample.payload.to_bytes(), msg_type)
            except ProtocolError as e:
                self.drops.add(key, str(e))
                return
            try:
                handler(key, msg)
            except Exception:
                self.handler_errors += 1
                log.exception("handler for %s failed", key)

        self._held.append(self.session.declare_subscriber(key_expr, on_sample))

    def subscribe_queue(self, key_expr: str, msg_type: type) -> queue.SimpleQueue:
        """A queue that receives (key, message) for every valid message."""
        q: queue.SimpleQueue = queue.SimpleQueue()
        self.subscribe(key_expr, msg_type, lambda k, m: q.put((k, m)))
        return q

    # -------------------------------------------------------------------- queries

    def serve(self, key: str, answer: Callable[[], bytes | None]) -> None:
        """Answer every query on `key` with `answer()`'s bytes, on a Zenoh thread (no reply
        while it returns None)."""

        def on_query(query: zenoh.Query) -> None:
            try:
                payload = answer()
                if payload is not None:
                    query.reply(key, payload)
            except Exception:
                self.handler_errors += 1
                log.exception("queryable %s failed", key)

        self._held.append(self.session.declare_queryable(key, on_query))

    def query(self, key_expr: str, timeout: float = 2.0) -> list[tuple[str, bytes]]:
        """(key, payload) of every reply to a query on `key_expr` within `timeout` seconds."""
        out = []
        for reply in self.session.get(key_expr, timeout=timeout):
            if reply.ok is not None:
                out.append((str(reply.ok.key_expr), reply.ok.payload.to_bytes()))
        return out

    # ----------------------------------------------------------------- liveliness

    def declare_alive(self, role: str, ident: str) -> None:
        """Declare this process's liveliness token alive/{role}/{ident}."""
        self._held.append(self.session.liveliness().declare_token(self.keys.alive(role, ident)))

    def watch_alive(self, key_expr: str, on_change: Callable[[str, str, bool], None]) -> None:
        """on_change(role, ident, present) for tokens present now and every later change."""

        def on_sample(sample: zenoh.Sample) -> None:
            parsed = self.keys.alive_of(str(sample.key_expr))
            if parsed is None:
                return
            try:
                on_change(parsed[0], parsed[1], sample.kind == zenoh.SampleKind.PUT)
            except Exception:
                self.handler_errors += 1
                log.exception("liveliness handler failed")

        self._held.append(
            self.session.liveliness().declare_subscriber(key_expr, on_sample, history=True))

    def alive_now(self, key_expr: str | None = None, timeout: float = 1.0,
                  keys: Keys | None = None) -> list[tuple[str, str]]:
        """(role, id) of the tokens alive now under key_expr (default: the whole fleet of
        `keys`, this node's fleet unless given)."""
        keys = keys or self.keys
        out = []
        replies = self.session.liveliness().get(key_expr or keys.all_alive(), timeout=timeout)
        for reply in replies:
            if reply.ok is not None:
                parsed = keys.alive_of(str(reply.ok.key_expr))
                if parsed:
                    out.append(parsed)
        return sorted(out)

    def fleets(self, timeout: float = 1.0) -> list[str]:
        """Names of the fleets with a live process reachable from this session."""
        from swarm.bus.keys import ANY_FLEET_ALIVE, fleet_of

        found = set()
        for reply in self.session.liveliness().get(ANY_FLEET_ALIVE, timeout=timeout):
            if reply.ok is not None:
                f = fleet_of(str(reply.ok.key_expr))
                if f:
                    found.add(f)
        return sorted(found)

    def close(self) -> None:
        for h in reversed(self._held):
            try:
                h.undeclare()
            except Exception:  # already gone with the session; nothing to keep
                pass
        self._held.clear()
        try:
            self.session.close()
        except Exception:
            pass

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
