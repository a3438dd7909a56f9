from __future__ import annotations

import threading

import pytest

from swarm.bus.node import Node
from swarm.bus.session import SessionSpec, build_config, check_endpoint, client_endpoint
from swarm.errors import BusError


def test_endpoints():
    assert check_endpoint("tcp/127.0.0.1:7447") == "tcp/127.0.0.1:7447"
    with pytest.raises(BusError, match="not a Zenoh locator"):
        check_endpoint("127.0.0.1:7447")
    assert client_endpoint("tcp/0.0.0.0:7447") == "tcp/127.0.0.1:7447"
    assert client_endpoint("tcp/10.1.2.3:7000") == "tcp/10.1.2.3:7000"


def test_bad_mode_and_missing_file(tmp_path):
    with pytest.raises(BusError, match="mode 'boss' is not allowed"):
        build_config(SessionSpec(mode="boss"))
    with pytest.raises(BusError, match="zenoh config file not found"):
        build_config(SessionSpec(config_file=str(tmp_path / "nope.json5")))


def test_json5_config_file_is_applied_first(tmp_path):
    f = tmp_path / "zenoh.json5"
    f.write_text('{ mode: "peer", scouting: { multicast: { enabled: true } } }')
    conf = build_config(SessionSpec(mode="client", config_file=str(f)))
    assert '"client"' in conf.get_json("mode")  # explicit options override the file
    assert conf.get_json("scouting/multicast/enabled") == "false"


def test_invalid_json5_file(tmp_path):
    f = tmp_path / "bad.json5"
    f.write_text("{ mode: ")
    with pytest.raises(BusError, match="is invalid"):
        build_config(SessionSpec(config_file=str(f)))


def test_router_and_client_on_loopback():
    from swarm.bus.session import free_tcp_endpoint

    ep = free_tcp_endpoint()
    with Node(SessionSpec(mode="router", listen=(ep,)), "t") as router:
        with Node(SessionSpec(mode="client", connect=(ep,)), "t") as client:
            seen = threading.Event()
            router.watch_alive(router.keys.all_alive(),
                               lambda role, i, present: present and seen.set())
            client.declare_alive("robot", "r1")
            assert seen.wait(5.0)
            assert ("robot", "r1") in router.alive_now(timeout=2.0)
