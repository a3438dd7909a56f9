"""PyBullet, imported once without its build banner.

PyBullet's C module prints "pybullet build time: ..." when it is first imported (to stderr in
the 3.2 wheels, to stdout in some builds), bypassing sys.stdout and sys.stderr, so the line lands
in the middle of command-line output and logs. The world modules therefore import PyBullet
through here (`from world.engine import pybullet as p`): the first import runs with the process'
file descriptors 1 and 2 pointed at the null device, and both are restored right after, also
when the import fails (its exception is raised as usual). Whatever other threads write to those
descriptors during the import (tens of milliseconds, once per process) is discarded as well.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType


def _flush_c_stdio() -> None:
    """Flush the C library's stdout buffer (a banner printed with printf may still sit there)."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # pragma: no cover - no C library to ask
        pass


def _import_quietly() -> ModuleType:
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    try:
        null = os.open(os.devnull, os.O_WRONLY)
    except OSError:  # pragma: no cover - no null device
        import pybullet

        return pybullet
    saved: list[tuple[int, int]] = []
    try:
        for fd in (1, 2):
            try:
                copy = os.dup(fd)
            except OSError:  # descriptor closed: nothing to protect
                continue
            saved.append((fd, copy))
            os.dup2(null, fd)
        import pybullet

        _flush_c_stdio()
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)
    return pybullet


pybullet = _import_quietly()

__all__ = ["pybullet"]
