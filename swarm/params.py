"""One schema for every config table: declared fields, checked and converted by one piece of code.

A config table is a frozen dataclass that derives from `Params` and declares each field with
`param(default, lo=, hi=, gt=, choices=, integer=, optional=)`; the field's annotation gives its
type (bool, int, float, str, a nested table, a tuple, `X | None`). The same code then

- loads a TOML table (`build`: unknown keys, missing keys, types, bounds; a list becomes a tuple,
  an integer a float where the field is a float),
- checks a config made in code (`Params.__post_init__` runs `validate`), and
- writes and reads plain data for checkpoints (`Params.to_dict`, `Params.from_dict`).

Every message names the key, the value and what is allowed. The key is where the table sits:
`build` passes its path down ("robots[0].skill.max_centers"); a config made in code is named by
the class's `key` ("skill.max_centers"). Rules between fields are a class's `check()`, which
raises `Invalid(field, message)`; the prefix is added here, never typed by hand.

A part's parameters are derived from its parent's (`derive`, fields of the same name) and declare
the shared fields with `inherit`, so a bound is written once. Pure and light: `swarm.config`
imports it, and it imports nothing of the layers.
"""

from __future__ import annotations

import contextvars
import dataclasses
import functools
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import field
from typing import Any, ClassVar, TypeVar

from swarm.errors import ConfigError

T = TypeVar("T")

_MISSING = dataclasses.MISSING


def param(default: Any = _MISSING, *, lo: float | None = None, hi: float | None = None,
          gt: float | None = None, choices: tuple | None = None, integer: bool = False,
          optional: bool = False, factory: Any = _MISSING) -> Any:
    """A dataclass field with what is allowed in its metadata: `lo <= v <= hi`, `v > gt`, `v` one
    of `choices` (each item, for a tuple); `integer` and `optional` are also read from the type
    (`int`, `X | None`). `factory` makes a mutable or nested default."""
    meta = {"lo": gt if gt is not None else lo, "hi": hi, "lo_open": gt is not None,
            "choices": choices, "integer": integer, "optional": optional}
    if factory is not _MISSING:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


def inherit(parent: type, name: str) -> Any:
    """The field `name` of `parent` declared again (default and bounds): a part's parameter that
    is its parent config's, so the bound is written once."""
    f = _fields(parent)[name]
    if f.default_factory is not _MISSING:
        return field(default_factory=f.default_factory, metadata=f.metadata)
    return field(default=f.default, metadata=f.metadata)


def derive(cls: type[T], parent: Any, **extra: Any) -> T:
    """A `cls` with every field that `parent` has by the same name copied from it, plus `extra`."""
    names = set(_fields(type(parent)))
    values = {n: getattr(parent, n) for n in _fields(cls) if n in names}
    return cls(**{**values, **extra})


class Invalid(Exception):
    """Raised by a `check()`: `field` (None: the table itself) and what is wrong with it."""

    def __init__(self, field: str | None, message: str) -> None:
        super().__init__(message)
        self.field = field
        self.message = message


_WHERE: contextvars.ContextVar[tuple[type, str] | None] = contextvars.ContextVar("where", default=None)
"""(class, key) of the table `build` is constructing, so that its checks name the right key."""


class Params:
    """Base of a config table (a frozen dataclass with `param` fields); `key` names it when it is
    made in code (e.g. "skill"), `build` names it by where it sits in a file."""

    _key: ClassVar[str] = ""

    def __init_subclass__(cls, key: str | None = None, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if key is not None:
            cls._key = key

    def __post_init__(self) -> None:
        where = _WHERE.get()
        validate(self, where[1] if where is not None and where[0] is type(self) else self._key)

    def check(self) -> None:
        """Rules between fields; raise `Invalid(field, message)`. None by default."""

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, numbers, strings, None) for a checkpoint or a TOML table."""
        return to_plain(self)

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any]) -> T:
        """The config of `to_dict`; an unknown key is a ConfigError naming it."""
        return build(cls, data, cls._key)  # type: ignore[attr-defined]


@functools.cache
def _fields(cls: type) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _bound(v: float) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _allowed(meta: Mapping[str, Any]) -> str:
    lo, hi, open_lo = meta.get("lo"), meta.get("hi"), meta.get("lo_open")
    if lo is not None and hi is not None:
        return f"{'(' if open_lo else '['}{lo}, {hi}]"
    if lo is not None:
        return f"{'>' if open_lo else '>='} {_bound(lo)}"
    return f"<= {_bound(hi)}"


def convert(value: Any, tp: Any, key: str, meta: Mapping[str, Any] | None = None,
            field_key: str | None = None) -> Any:
    """`value` as the annotated type `tp` within the bounds of `meta`; ConfigError naming `key`
    (a bad item of a list by its index, one outside the bounds by the list's `field_key`)."""
    meta = meta or {}
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        if len(args) > 1:  # e.g. int | tuple[int, ...]: chosen by the value's kind
            seq = [a for a in args if typing.get_origin(a) is tuple]
            table = [a for a in args if dataclasses.is_dataclass(a)]
            rest = [a for a in args if a not in seq and a not in table]
            kind = seq if isinstance(value, list | tuple) else table if isinstance(value, Mapping) else rest
            args = kind or args
        return convert(value, args[0], key, meta, field_key)
    if value is None:
        if meta.get("optional"):
            return None
        raise ConfigError(f"{key}: None is not allowed; give a value")
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a table, got {value!r}")
        return build(tp, value, key)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert(v, args[0], f"{key}[{i}]", meta, key) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key}: expected {len(args)} values, got {len(value)}: {value!r}")
        return tuple(convert(v, a, f"{key}[{i}]", meta, key) for i, (v, a) in enumerate(zip(value, args)))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if tp is int or (tp is float and meta.get("integer")):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        out = value
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        out = float(value)
        if not math.isfinite(out):
            raise ConfigError(f"{key}: expected a finite number, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        out = value
    else:  # pragma: no cover - a schema error, not a user error
        raise TypeError(f"unsupported config type {getattr(tp, '__name__', tp)} at {key}")
    key = field_key or key
    choices = meta.get("choices")
    if choices is not None and out not in choices:
        allowed = " | ".join(repr(c) for c in choices)
        raise ConfigError(f"{key}: {out!r} is not allowed; use one of {allowed}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is not None and (out <= lo if meta.get("lo_open") else out < lo)
            or hi is not None and out > hi):
        raise ConfigError(f"{key}: {out!r} is out of range; allowed {_allowed(meta)}")
    return out


def validate(obj: Any, prefix: str) -> None:
    """Check and convert every field of the dataclass `obj` in place (lists become tuples,
    integers floats where declared), then its `check()`; ConfigError naming `prefix.field`."""
    hints = _hints(type(obj))
    for name, f in _fields(type(obj)).items():
        value = getattr(obj, name)
        new = convert(value, hints[name], _join(prefix, name), f.metadata)
        if new is not value:
            object.__setattr__(obj, name, new)
    check = getattr(obj, "check", None)
    if check is not None:
        try:
            check()
        except Invalid as e:
            where = prefix if e.field is None else _join(prefix, e.field)
            raise ConfigError(f"{where}: {e.message}" if where else e.message) from None


def build(cls: type[T], table: Mapping[str, Any], prefix: str) -> T:
    """The `cls` of a parsed TOML table at `prefix` ("" for the top): unknown and missing keys,
    types and bounds are ConfigErrors naming the key."""
    if not isinstance(table, Mapping):
        raise ConfigError(f"{prefix}: expected a table, got {table!r}")
    hints, fields = _hints(cls), _fields(cls)
    unknown = sorted(set(table) - set(fields))
    if unknown:
        allowed = ", ".join(sorted(fields))
        raise ConfigError(f"unknown key {_join(prefix, unknown[0])}; allowed keys here: {allowed}")
    kwargs = {}
    for name, f in fields.items():
        key = _join(prefix, name)
        if name in table:
            kwargs[name] = convert(table[name], hints[name], key, f.metadata)
        elif f.default is _MISSING and f.default_factory is _MISSING:
            raise ConfigError(f"missing required key {key}")
    token = _WHERE.set((cls, prefix))
    try:
        return cls(**kwargs)
    finally:
        _WHERE.reset(token)


def to_plain(obj: Any) -> dict[str, Any]:
    """Plain data (lists, numbers, strings, None) for a checkpoint or a TOML table."""
    out = dataclasses.asdict(obj)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}
