"""Zenoh session configuration in one place (STYLE.md: zenoh-python's `common.py`).

Every process opens its session through `open_session`: the supervisor and `swarm router` as a
router (the embedded router of the eclipse-zenoh package), the world and the robots as clients
connected to it. Multicast scouting is off unless asked for, so tests and runs on one machine see
no surprise peers. A standard Zenoh json5 config file, when given, is applied first and the
explicit options override it.
"""

from __future__ import annotations

import json
import logging
import re
import socket
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import zenoh

from swarm.errors import BusError

log = logging.getLogger(__name__)

MODES = ("router", "peer", "client")


@dataclass(frozen=True)
class SessionSpec:
    """How to open one process's Zenoh session."""

    mode: str = "client"
    """router | peer | client."""
    listen: tuple[str, ...] = ()
    """Endpoints to listen on, e.g. tcp/0.0.0.0:7447."""
    connect: tuple[str, ...] = ()
    """Endpoints to connect to, e.g. tcp/192.168.1.10:7447."""
    multicast_scouting: bool = False
    """Zenoh multicast scouting."""
    config_file: str | None = None
    """Optional standard Zenoh json5 config file, applied first."""
    connect_timeout: float = 0.0
    """Seconds a client keeps trying to reach its router before giving up (0: one try)."""


def client_spec(connect: str | Sequence[str], *, connect_timeout: float,
                config_file: str | Path | None = None, multicast_scouting: bool = False,
                listen: Sequence[str] = ()) -> SessionSpec:
    """The spec of a process that connects to a router: `connect` is one endpoint or several,
    tried for `connect_timeout` seconds; `config_file` a Zenoh json5 file (a secure-mode
    credential, bus.zenoh_config or --zenoh-config). One that also listens (`swarm world
    --listen`, `swarm robot --listen`) is a peer."""
    return SessionSpec(mode="peer" if listen else "client",
                       connect=(connect,) if isinstance(connect, str) else tuple(connect),
                       listen=tuple(listen), multicast_scouting=multicast_scouting,
                       config_file=None if config_file is None else str(config_file),
                       connect_timeout=connect_timeout)


_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/.+$")


def check_endpoint(endpoint: str) -> str:
    """The endpoint if it looks like a Zenoh locator, else BusError with an example."""
    if not _ENDPOINT.match(endpoint):
        raise BusError(f"endpoint {endpoint!r} is not a Zenoh locator; write e.g. tcp/127.0.0.1:7447")
    return endpoint


def build_config(spec: SessionSpec) -> zenoh.Config:
    """A zenoh.Config for this spec."""
    if spec.mode not in MODES:
        raise BusError(f"mode {spec.mode!r} is not allowed; use one of {' | '.join(MODES)}")
    if spec.config_file:
        path = Path(spec.config_file)
        if not path.is_file():
            raise BusError(f"zenoh config file not found: {path}")
        try:
            conf = zenoh.Config.from_file(str(path))
        except zenoh.ZError as e:
            raise BusError(f"zenoh config file {path} is invalid: {_short(e)}") from None
    else:
        conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(spec.mode))
    if spec.listen:
        conf.insert_json5("listen/endpoints", json.dumps([check_endpoint(e) for e in spec.listen]))
    if spec.connect:
        conf.insert_json5("connect/endpoints", json.dumps([check_endpoint(e) for e in spec.connect]))
        if spec.connect_timeout > 0:
            conf.insert_json5("connect/timeout_ms", json.dumps(int(spec.connect_timeout * 1000)))
            conf.insert_json5("connect/exit_on_failure", "true")
    conf.insert_json5("scouting/multicast/enabled", json.dumps(spec.multicast_scouting))
    if spec.mode == "router":
        # A router in a test or on a laptop should not try to reach peers it was not told about.
        conf.insert_json5("scouting/gossip/enabled", "false")
    return conf


def _short(e: Exception) -> str:
    """Zenoh error text without the Rust source locations."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", str(e)).strip()


def open_session(spec: SessionSpec) -> zenoh.Session:
    """Open a session; BusError with one clear line on failure (port in use, unreachable)."""
    conf = build_config(spec)
    try:
        return zenoh.open(conf)
    except zenoh.ZError as e:
        text = _short(e)
        if "Address already in use" in text:
            where = ", ".join(spec.listen)
            raise BusError(f"cannot listen on {where}: address already in use "
                           "(another router running? pick another --listen port)") from None
        if "Unable to connect" in text:
            where = ", ".join(spec.connect)
            raise BusError(f"router unreachable at {where}: start `swarm router` there "
                           "or fix --connect") from None
        raise BusError(f"cannot open zenoh session: {text}") from None


def free_tcp_endpoint(host: str = "127.0.0.1") -> str:
    """A tcp endpoint on a port that is free right now (for the embedded router)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        port = s.getsockname()[1]
    return f"tcp/{host}:{port}"


def client_endpoint(listen: str) -> str:
    """The endpoint a local client uses to reach a router listening on `listen`."""
    proto, _, addr = listen.partition("/")
    host, _, port = addr.rpartition(":")
    if host in ("0.0.0.0", "[::]", ""):
        host = "127.0.0.1"
    return f"{proto}/{host}:{port}"
