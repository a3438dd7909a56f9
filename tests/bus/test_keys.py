from __future__ import annotations

import pytest

from swarm.bus.keys import Keys

K = Keys("f1")


def test_keys_follow_design():
    assert K.perception("r1") == "swarm/f1/robot/r1/perception"
    assert K.cmd("r1") == "swarm/f1/robot/r1/cmd"
    assert K.status("r1") == "swarm/f1/robot/r1/status"
    assert K.knowledge("r1") == "swarm/f1/robot/r1/knowledge"
    assert K.all_knowledge() == "swarm/f1/robot/*/knowledge"
    assert K.events() == "swarm/f1/world/events"
    assert K.truth() == "swarm/f1/world/truth"
    assert K.alive("robot", "r1") == "swarm/f1/alive/robot/r1"
    assert K.all_cmds() == "swarm/f1/robot/*/cmd"
    assert K.all_alive() == "swarm/f1/alive/**"
    assert K.all_alive("robot") == "swarm/f1/alive/robot/*"


def test_parsing():
    assert K.robot_of("swarm/f1/robot/r7/cmd") == "r7"
    assert K.robot_of("swarm/f2/robot/r7/cmd") is None
    assert K.robot_of("swarm/f1/robot/r7/cmd/extra") is None
    assert K.alive_of("swarm/f1/alive/world/world") == ("world", "world")
    assert K.alive_of("swarm/f1/alive/world") is None


def test_unknown_role():
    with pytest.raises(ValueError):
        K.alive("dragon", "x")
