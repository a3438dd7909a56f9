"""Secure mode (issue 8): only the right process in, and each only where it belongs.

`write_credentials` makes, in `<run dir>/secrets/` (a directory and files readable by the owner
only), one random password per identity — the router, the supervisor, a monitor, the world and
every robot —, the router's password dictionary, the router's Zenoh config and one client config
per identity. Every process opens its session with its own file (`--zenoh-config`), so the router
authenticates each session (Zenoh's user/password authentication, `transport/auth/usrpwd`) and
applies an access-control list (`access_control`) whose default is deny:

- robot R may publish only robot/R/cmd and robot/R/status, declare only its liveliness token
  alive/robot/R, and subscribe only to robot/R/perception; it answers queries on
  robot/R/knowledge (its queryable), which only the supervisor and monitors may send;
- the world publishes every perception, world/events and world/truth and its token, reads every
  command and watches liveliness;
- robot R may also publish robot/R/recognition (its newest recognition, for the view);
- the supervisor and monitors read status, events, truth and recognitions and watch liveliness;
  the supervisor publishes only supervisor/events (its restarts), a monitor nothing (a
  monitor's credentials cannot forge an `end` event, a restart or a robot's token);
- nobody else gets anything: no robot reads world/truth or another robot's perception, and a
  robot's put on another robot's command key is dropped at the router.

With `tls_certificate`, `tls_private_key` and `tls_root_ca` the router listens on tls/ and every
client checks its certificate (transport/link/tls). Facts checked here (zenoh 1.x): rules need
`rules`, `subjects` and `policies` together; a subscriber receives only if both its
declare_subscriber (ingress) and the data (egress) are allowed; a publisher must also be allowed
to *learn of* the subscribers (declare_subscriber, egress, on the keys it publishes): without it
zenoh's write-side filtering drops every put after the first few, as nobody seems to listen; a
wrong password makes the session fail to open.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path

from swarm.bus.keys import Keys
from swarm.rundir import RunDir

CONTROL = ("supervisor", "monitor")
"""Identities that only watch (the supervisor's own session, and `swarm status`-like tools)."""


@dataclass(frozen=True)
class Credentials:
    """Where one run's secure-mode files are."""

    directory: Path
    router: Path
    """The router's config (ACL, dictionary)."""
    control: dict[str, Path]
    """"world", "supervisor", "monitor" → its client config."""
    robots: dict[str, Path]
    """Robot id → its client config (kept apart: a robot may be called "world")."""


def _rule(rid: str, messages: list[str], keys: list[str], flows: tuple[str, ...]) -> dict:
    return {"id": rid, "permission": "allow", "flows": list(flows), "messages": messages, "key_exprs": keys}


def access_control(fleet: str, robot_ids: list[str]) -> dict:
    """Zenoh's `access_control` section for this fleet (module docstring)."""
    k = Keys(fleet)
    pub, sub = ["put", "delete"], ["declare_subscriber"]
    watch_in, watch_out = ["declare_liveliness_subscriber", "liveliness_query"], ["liveliness_token", "reply"]
    world_out = [k.all_perceptions(), k.events(), k.truth()]
    control_in = [k.events(), k.truth(), k.all_status(), k.all_recognitions(), k.supervisor_events()]
    rules = [
        # what an identity publishes (ingress), and learning of its subscribers (egress: zenoh's
        # write-side filtering sends nothing to a key nobody seems to listen on)
        _rule("world-pub", pub, world_out, ("ingress",)),
        _rule("world-pub-matching", sub, world_out, ("egress",)),
        _rule("world-token", ["liveliness_token"], [k.alive("world", "*")], ("ingress",)),
        # what it reads: its subscription (ingress) and the data (egress) — never a put of its own
        _rule("world-sub", sub, [k.all_cmds()], ("ingress",)),
        _rule("world-sub-data", pub, [k.all_cmds()], ("egress",)),
        _rule("control-sub", sub, control_in, ("ingress",)),
        _rule("control-sub-data", pub, control_in, ("egress",)),
        _rule("control-token", ["liveliness_token"], [k.alive("supervisor", "*"), k.alive("monitor", "*")],
              ("ingress",)),
        # asking robots for their knowledge: the query goes in, the replies come out
        _rule("control-query", ["query"], [k.all_knowledge()], ("ingress",)),
        _rule("control-query-reply", ["reply"], [k.all_knowledge()], ("egress",)),
        _rule("supervisor-pub", pub, [k.supervisor_events()], ("ingress",)),
        _rule("supervisor-pub-matching", sub, [k.supervisor_events()], ("egress",)),
        # watching liveliness: subscribe and query (ingress), tokens and replies (egress)
        _rule("watch-in", watch_in, [k.all_alive()], ("ingress",)),
        _rule("watch-out", watch_out, [k.all_alive()], ("egress",)),
    ]
    subjects = [{"id": "world", "usernames": ["world"]}, {"id": "supervisor", "usernames": ["supervisor"]},
                {"id": "monitor", "usernames": [u for u in CONTROL if u != "supervisor"]}]
    world_rules = ["world-pub", "world-pub-matching", "world-token", "world-sub", "world-sub-data",
                   "watch-in", "watch-out"]
    policies = [{"rules": world_rules, "subjects": ["world"]},
                {"rules": ["control-sub", "control-sub-data", "control-token", "watch-in", "watch-out",
                           "control-query", "control-query-reply"],
                 "subjects": ["supervisor", "monitor"]},
                {"rules": ["supervisor-pub", "supervisor-pub-matching"], "subjects": ["supervisor"]}]
    for r in robot_ids:
        out = [k.cmd(r), k.status(r), k.recognition(r)]
        rules.append(_rule(f"robot-{r}-pub", pub, out, ("ingress",)))
        # the world's and the supervisor's subscriptions are wildcards (robot/*/cmd): ACL matching
        # is by inclusion, so the robot may learn of those declarations (not of their data)
        rules.append(_rule(f"robot-{r}-pub-matching", sub,
                           [*out, k.all_cmds(), k.all_status(), k.all_recognitions()], ("egress",)))
        rules.append(_rule(f"robot-{r}-live", ["liveliness_token"], [k.alive("robot", r)], ("ingress",)))
        rules.append(_rule(f"robot-{r}-sub", sub, [k.perception(r)], ("ingress",)))
        rules.append(_rule(f"robot-{r}-sub-data", pub, [k.perception(r)], ("egress",)))
        # its knowledge queryable: declared and answered (ingress), the queries delivered (egress)
        rules.append(_rule(f"robot-{r}-serve", ["declare_queryable", "reply"], [k.knowledge(r)],
                           ("ingress",)))
        rules.append(_rule(f"robot-{r}-serve-query", ["query"], [k.knowledge(r), k.all_knowledge()],
                           ("egress",)))
        names = [f"robot-{r}-{x}" for x in ("pub", "pub-matching", "live", "sub", "sub-data", "serve",
                                              "serve-query")]
        subjects.append({"id": f"robot-{r}", "usernames": [user_of(r)]})
        policies.append({"rules": names, "subjects": [f"robot-{r}"]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


def user_of(robot_id: str) -> str:
    """The Zenoh user name of a robot (a prefix: a robot called "world" may not pose as the world)."""
    return f"robot-{robot_id}"


def _write_private(path: Path, text: str) -> None:
    """Owner-only from the first byte (fchmod before writing, when the file existed), no symlinks."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
    os.fchmod(fd, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)


def write_credentials(run_dir: Path, fleet: str, robot_ids: list[str], tls: dict[str, str] | None = None
                      ) -> Credentials:
    """Generate the passwords and configs of one run (module docstring); owner-only files."""
    d = RunDir(run_dir).secrets
    d.mkdir(parents=True, exist_ok=True)
    os.chmod(d, 0o700)
    users = ["world", *CONTROL, *(user_of(r) for r in robot_ids)]
    passwords = {u: secrets.token_urlsafe(24) for u in ["router", *users]}
    dictionary = d / "dictionary.txt"
    _write_private(dictionary, "".join(f"{u}:{passwords[u]}\n" for u in users))
    usrpwd = {"user": "router", "password": passwords["router"], "dictionary_file": str(dictionary.resolve())}
    router_conf: dict = {"transport": {"auth": {"usrpwd": usrpwd}},
                         "access_control": access_control(fleet, robot_ids)}
    if tls:
        router_conf["transport"]["link"] = {"tls": {"listen_certificate": tls["certificate"],
                                                    "listen_private_key": tls["private_key"],
                                                    "root_ca_certificate": tls["root_ca"]}}
    router = d / "router.json5"
    _write_private(router, json.dumps(router_conf, indent=1))
    files = {}
    for u in users:
        conf: dict = {"transport": {"auth": {"usrpwd": {"user": u, "password": passwords[u]}}}}
        if tls:
            conf["transport"]["link"] = {"tls": {"root_ca_certificate": tls["root_ca"]}}
        files[u] = d / f"{u}.json5"
        _write_private(files[u], json.dumps(conf, indent=1))
    return Credentials(d, router, {u: files[u] for u in ("world", *CONTROL)},
                       {r: files[user_of(r)] for r in robot_ids})
