"""Every key expression of the fleet (DESIGN.md, "Key expressions"), all under swarm/{fleet}/.

No other module spells a key: the world, the robots, the supervisor and the tools call these.
"""

from __future__ import annotations

from dataclasses import dataclass

ROLES = ("world", "robot", "supervisor", "monitor")
"""Roles that declare liveliness tokens."""


@dataclass(frozen=True)
class Keys:
    """Key expressions of one fleet."""

    fleet: str

    @property
    def root(self) -> str:
        return f"swarm/{self.fleet}"

    def perception(self, robot_id: str) -> str:
        return f"{self.root}/robot/{robot_id}/perception"

    def cmd(self, robot_id: str) -> str:
        return f"{self.root}/robot/{robot_id}/cmd"

    def status(self, robot_id: str) -> str:
        return f"{self.root}/robot/{robot_id}/status"

    def knowledge(self, robot_id: str) -> str:
        """A robot's knowledge queryable (its last checkpoint; supervisor and monitors ask)."""
        return f"{self.root}/robot/{robot_id}/knowledge"

    def all_knowledge(self) -> str:
        return f"{self.root}/robot/*/knowledge"

    def recognition(self, robot_id: str) -> str:
        """An imitating robot's newest recognition of a demonstrator (robot → monitors)."""
        return f"{self.root}/robot/{robot_id}/recognition"

    def events(self) -> str:
        return f"{self.root}/world/events"

    def supervisor_events(self) -> str:
        """What the supervisor did (restarts, hung robots), as events (supervisor → monitors)."""
        return f"{self.root}/supervisor/events"

    def truth(self) -> str:
        return f"{self.root}/world/truth"

    def alive(self, role: str, ident: str) -> str:
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; use one of {ROLES}")
        return f"{self.root}/alive/{role}/{ident}"

    # wildcards for subscribers

    def all_cmds(self) -> str:
        return f"{self.root}/robot/*/cmd"

    def all_perceptions(self) -> str:
        return f"{self.root}/robot/*/perception"

    def all_status(self) -> str:
        return f"{self.root}/robot/*/status"

    def all_recognitions(self) -> str:
        return f"{self.root}/robot/*/recognition"

    def all_alive(self, role: str | None = None) -> str:
        return f"{self.root}/alive/{role}/*" if role else f"{self.root}/alive/**"

    # parsing

    def robot_of(self, key: str) -> str | None:
        """The robot id in a robot/{id}/... key of this fleet, None for any other key."""
        prefix = f"{self.root}/robot/"
        if not key.startswith(prefix):
            return None
        rest = key[len(prefix):].split("/")
        return rest[0] if len(rest) == 2 and rest[0] else None

    def alive_of(self, key: str) -> tuple[str, str] | None:
        """(role, id) of an alive/{role}/{id} key of this fleet, None for any other key."""
        prefix = f"{self.root}/alive/"
        if not key.startswith(prefix):
            return None
        rest = key[len(prefix):].split("/")
        return (rest[0], rest[1]) if len(rest) == 2 and all(rest) else None


ANY_FLEET_ALIVE = "swarm/*/alive/**"
"""Liveliness tokens of every fleet (for `swarm status` without --fleet)."""


def fleet_of(key: str) -> str | None:
    """The fleet of any swarm/{fleet}/... key."""
    parts = key.split("/")
    return parts[1] if len(parts) > 2 and parts[0] == "swarm" and parts[1] else None
