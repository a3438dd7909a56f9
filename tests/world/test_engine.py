"""Importing the world: `import world` is cheap, and PyBullet's build banner is not printed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _python(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=60, check=True)


def test_importing_the_package_does_not_import_pybullet():
    out = _python("import sys, world; print('pybullet' in sys.modules, 'world.sim' in sys.modules)")
    assert out.stdout.split() == ["False", "False"]


def test_pybullet_banner_is_not_printed_and_output_still_flows():
    out = _python("import sys; print('before'); print('err-before', file=sys.stderr)\n"
                  "from world import Simulation\n"
                  "import pybullet\n"
                  "print('after', Simulation.__name__); print('err-after', file=sys.stderr)")
    assert out.stdout.split() == ["before", "after", "Simulation"]
    assert out.stderr.split() == ["err-before", "err-after"]
    assert "build time" not in out.stdout + out.stderr
