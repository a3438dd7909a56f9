"""Declared, self-validating parameters for the layers' frozen config dataclasses.

Every field made with `param` carries `lo`/`hi`/`choices`/`integer`/`optional` in its metadata,
the convention `swarm.config` reads to validate a TOML table generically; `check_fields` checks
the same bounds in `__post_init__`, so a config built in code is never invalid either. Pure.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any

from swarm.errors import ConfigError


def param(default: Any = dataclasses.MISSING, *, lo: float | None = None, hi: float | None = None,
          choices: tuple | None = None, integer: bool = False, optional: bool = False) -> Any:
    """A dataclass field with its allowed values in the metadata."""
    meta = {"lo": lo, "hi": hi, "choices": choices, "integer": integer, "optional": optional}
    return field(default=default, metadata=meta)


def check_fields(obj: Any, prefix: str) -> None:
    """Raise ConfigError naming `prefix.field`, the value and what is allowed, for the first bad field."""
    for f in dataclasses.fields(obj):
        check_field(f, getattr(obj, f.name), f"{prefix}.{f.name}")


def check_field(f: dataclasses.Field, value: Any, key: str) -> None:
    """Validate one value (or each item of a tuple) against the field's metadata."""
    lo, hi, choices = f.metadata.get("lo"), f.metadata.get("hi"), f.metadata.get("choices")
    if value is None:
        if not f.metadata.get("optional"):
            raise ConfigError(f"{key}: None is not allowed; give a value")
        return
    if isinstance(f.default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return
    items = value if isinstance(value, tuple) else (value,)
    for v in items:
        if choices is not None:
            if v not in choices:
                raise ConfigError(f"{key}: {v!r} is not allowed; use one of {', '.join(choices)}")
            continue
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(f"{key}: expected a number, got {v!r}")
        if f.metadata.get("integer") and not isinstance(v, int):
            raise ConfigError(f"{key}: expected an integer, got {v!r}")
        if not math.isfinite(v):
            raise ConfigError(f"{key}: expected a finite number, got {v!r}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ConfigError(f"{key}: {v!r} is out of range; allowed [{lo}, {hi}]")


def to_plain(obj: Any) -> dict[str, Any]:
    """Plain data (lists, numbers, strings, None) for a checkpoint or a TOML table."""
    out = dataclasses.asdict(obj)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


def from_plain(cls: type, data: dict[str, Any], prefix: str) -> Any:
    """The config of `to_plain`; an unknown key is a ConfigError naming it."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{prefix}.{unknown[0]}: unknown key; allowed: {', '.join(sorted(names))}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})
