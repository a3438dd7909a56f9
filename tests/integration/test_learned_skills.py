"""A learning robot with `skills = "learned"` in ctf1 (real router, world and robot processes):
motor babbling in PyBullet makes the skill layer report the approach skill of Example 6.3 and
bind it to the object (Eq. 6.7), the strategy takes over, and the knowledge survives a restart.
"""

from __future__ import annotations

import json
import os
import signal

import pytest

from tests.integration.conftest import CONFIGS, pids, swarm_bg, watching_status

pytestmark = pytest.mark.integration

APPROACH = "decrease angle(object) + decrease distance(object)"


def _learned_ctf1(tmp_path):
    cfg = tmp_path / "learned.toml"
    cfg.write_text((CONFIGS / "ctf1.toml").read_text().replace(
        'controller = "scripted"',
        'controller = "learning"\nskills = "learned"\ncheckpoint_period = 5.0'))
    return cfg


def test_a_learning_robot_learns_to_approach_the_object_by_babbling(tmp_path, endpoint):
    rd = tmp_path / "run"
    proc = swarm_bg("up", str(_learned_ctf1(tmp_path)), "--sim-seconds", "2000", "--run-dir", str(rd),
                    "--listen", endpoint, "--quiet")
    try:
        with watching_status(endpoint, "ctf1", "r1") as (node, statuses):
            # babbling first: no actions, the strategy waits (§6.1.1)
            _, early = statuses.wait(lambda k, st: st.t >= 5.0, timeout=60)
            _, learned = statuses.wait(lambda k, st: st.extra.get("exploring", 1.0) == 0.0, timeout=300)
            statuses.wait(lambda k, st: st.t >= learned.t + 6.0, timeout=60)  # a checkpoint since
            saved = json.loads((rd / "knowledge" / "r1.json").read_text())
            os.kill(pids(rd)["r1"], signal.SIGKILL)
            _, after = statuses.wait(lambda k, st: st.restarts == 1, timeout=60)
    finally:
        proc.kill()
        proc.communicate(timeout=60)
    assert early.extra["exploring"] == 1.0 and early.extra["actions"] == 0.0
    assert early.state == "explore"
    names = _action_names(saved["controller"]["skill_layer"])
    print(f"learned at t = {learned.t:.0f} s: {names}")
    assert APPROACH in names
    assert learned.extra["skills_reliable"] >= 1 and learned.extra["actions"] == len(names)
    # the restarted robot continues with its skills and does not babble again
    assert after.extra["exploring"] == 0.0 and after.extra["actions"] == len(names)


def _action_names(layer: dict) -> list[str]:
    out = []
    for a in layer["actions"]:
        parts = [f"{control} {feature}({obj})"
                 for (feature, control, _), obj in zip(a["errors"], a["objects"])]
        out.append(" + ".join(parts))
    return out
