from __future__ import annotations

import json
import stat

import pytest

from swarm import config
from swarm.bus.security import access_control, write_credentials
from swarm.errors import ConfigError


def test_the_acl_denies_by_default_and_gives_each_robot_only_its_own_keys():
    acl = access_control("f", ["r1", "r2"])
    assert acl["enabled"] and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    assert rules["robot-r1-pub"]["key_exprs"] == ["swarm/f/robot/r1/cmd", "swarm/f/robot/r1/status",
                                                  "swarm/f/robot/r1/recognition"]
    # its knowledge is a queryable it answers; only the supervisor and monitors ask
    assert rules["robot-r1-serve"]["key_exprs"] == ["swarm/f/robot/r1/knowledge"]
    assert rules["robot-r1-serve"]["messages"] == ["declare_queryable", "reply"]
    asking = [pol["subjects"] for pol in acl["policies"] if "control-query" in pol["rules"]]
    assert asking == [["supervisor", "monitor"]]
    assert rules["robot-r1-pub"]["flows"] == ["ingress"]
    assert rules["robot-r1-pub"]["messages"] == ["put", "delete"]
    assert rules["robot-r1-sub"]["key_exprs"] == ["swarm/f/robot/r1/perception"]
    # nothing a robot may receive data on mentions the truth or another robot
    for r in ("r1", "r2"):
        for name in (f"robot-{r}-pub", f"robot-{r}-live", f"robot-{r}-sub"):
            keys = rules[name]["key_exprs"]
            assert all(f"/robot/{r}/" in k or k.endswith(f"/robot/{r}") for k in keys), name
    # readers never put: no ingress put/delete or token for the world's reads, the supervisor or a
    # monitor (their credentials cannot forge an `end` event or a robot's token)
    for rule in ("world-sub", "world-sub-data", "control-sub", "control-sub-data", "watch-in", "watch-out",
                 "robot-r1-sub", "robot-r1-sub-data"):
        r_ = rules[rule]
        writes = {"put", "delete", "liveliness_token"} & set(r_["messages"])
        assert not ("ingress" in r_["flows"] and writes), rule
    matching = rules["robot-r1-pub-matching"]
    assert matching["messages"] == ["declare_subscriber"] and matching["flows"] == ["egress"]
    policies = {p["subjects"][0]: p["rules"] for p in acl["policies"]}
    assert "robot-r2-pub" not in policies["robot-r1"]
    # the supervisor (alone) publishes its restarts on supervisor/events; a monitor puts nothing
    assert rules["supervisor-pub"]["key_exprs"] == ["swarm/f/supervisor/events"]
    granted = {s: [r for p in acl["policies"] if s in p["subjects"] for r in p["rules"]]
               for s in ("supervisor", "monitor")}
    assert "supervisor-pub" in granted["supervisor"] and "supervisor-pub" not in granted["monitor"]
    assert not any(rules[r]["flows"] == ["ingress"] and {"put", "delete"} & set(rules[r]["messages"])
                   for r in granted["monitor"])
    assert {s["id"]: s["usernames"] for s in acl["subjects"]}["monitor"] == ["monitor"]
    assert {s["id"]: s["usernames"] for s in acl["subjects"]}["robot-r1"] == ["robot-r1"]


def test_credentials_are_owner_only_and_robots_cannot_pose_as_the_world(tmp_path):
    creds = write_credentials(tmp_path, "f", ["world", "r1"])  # a robot whose id is "world"
    assert stat.S_IMODE(creds.directory.stat().st_mode) == 0o700
    for f in creds.directory.iterdir():
        assert stat.S_IMODE(f.stat().st_mode) == 0o600
    def user(path):
        return json.loads(path.read_text())["transport"]["auth"]["usrpwd"]["user"]

    assert user(creds.robots["r1"]) == "robot-r1" and user(creds.robots["world"]) == "robot-world"
    assert user(creds.control["world"]) == "world" and user(creds.control["supervisor"]) == "supervisor"
    lines = (creds.directory / "dictionary.txt").read_text().splitlines()
    assert len({line.split(":")[1] for line in lines}) == len(lines)  # a password each
    assert "robot-world" in (creds.directory / "dictionary.txt").read_text()
    router = json.loads(creds.router.read_text())
    assert router["access_control"]["default_permission"] == "deny"
    assert "link" not in router["transport"]


def test_tls_settings_reach_router_and_clients(tmp_path):
    tls = {"certificate": "/c.pem", "private_key": "/k.pem", "root_ca": "/ca.pem"}
    creds = write_credentials(tmp_path, "f", ["r1"], tls)
    assert json.loads(creds.router.read_text())["transport"]["link"]["tls"]["listen_certificate"] == "/c.pem"
    client = json.loads(creds.robots["r1"].read_text())
    assert client["transport"]["link"]["tls"]["root_ca_certificate"] == "/ca.pem"


def test_security_configs_that_cannot_work_fail_at_load(tmp_path):
    cert = tmp_path / "c.pem"
    cert.write_text("x")
    base = {"robots": [{"id": "r1"}]}
    with pytest.raises(ConfigError, match="TLS needs tls_certificate, tls_private_key and tls_root_ca"):
        config.from_dict({**base, "bus": {"security": {"enabled": True, "tls_certificate": str(cert)}}})
    with pytest.raises(ConfigError, match="bus.security.tls_root_ca: file not found"):
        config.from_dict({**base, "bus": {"security": {"tls_root_ca": str(tmp_path / "nope.pem")}}})
    zc = tmp_path / "z.json5"
    zc.write_text("{}")
    with pytest.raises(ConfigError, match="drop bus.zenoh_config"):
        config.from_dict({**base, "bus": {"zenoh_config": str(zc), "security": {"enabled": True}}})
