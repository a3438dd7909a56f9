"""Typed errors of the project. User-facing ones carry a one-line message that says what to do."""

from __future__ import annotations


class SwarmError(Exception):
    """Base of every error this project raises on purpose."""


class ConfigError(SwarmError):
    """A configuration value is missing, unknown or outside what is allowed."""


class ProtocolError(SwarmError):
    """A payload on the bus is malformed: wrong type, missing field, non-finite, too large."""


class BusError(SwarmError):
    """The bus cannot be opened: port in use, router unreachable, bad Zenoh config."""


class StartupError(SwarmError):
    """A process of the fleet could not start (e.g. robots did not come alive in time)."""
