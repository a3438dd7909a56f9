"""When an explorer is done (swarm/robot/explorer.py, pure: hand-made perceptions)."""

from __future__ import annotations

import numpy as np

from swarm import config
from swarm.protocol import Perception, SeenObject, SelfState
from swarm.robot.explorer import ExplorerController

SC = config.from_dict({"robots": [{"id": "r1", "controller": "explorer"},
                                  {"id": "w", "controller": "explorer", "explore_rounds": 0}]})


def obj(i: int, x: float, y: float = 0.0) -> SeenObject:
    return SeenObject(i, "cylinder", 0.06, 0.4, 1.0, 0.9, x, y, 0.2, 0.0)


def perc(tick: int, objects=()) -> Perception:
    return Perception(tick, tick * 0.1, SelfState(0.0, 0.0, "open", False, False, -1),
                      objects=tuple(objects), bases=(), robots=(), events=())


def explorer(rid: str = "r1") -> ExplorerController:
    return ExplorerController(SC, SC.robot(rid), np.random.default_rng(0),
                              rounds=SC.robot(rid).explore_rounds)


def test_it_is_done_when_every_object_seen_has_been_tried():
    c = explorer()
    assert not c.step(perc(0, [obj(0, 2.0), obj(1, 3.0)])).done
    c._finish()  # its sequence on the nearest one (object 0) ran to the end
    assert c._done == {0: 1}
    assert not c.step(perc(1, [obj(1, 3.0)])).done, "object 1 is still to try"
    assert c._target == 1
    c._finish()
    cmd = c.step(perc(2, [obj(0, 2.0), obj(1, 3.0)]))
    assert cmd.done and cmd.motor == (0.0, 0.0) and c.given_up == set()
    assert c.status_extra()["explore_done"] == 1.0


def test_an_object_lost_from_view_during_its_sequence_is_given_up():
    c = explorer()
    c.step(perc(0, [obj(0, 2.0)]))
    assert c.state() == "approach_push"
    c.step(perc(1, []))  # gone
    assert c.given_up == {0} and c._done == {0: 1}
    assert c.step(perc(2, [])).done
    assert c.knowledge()["given_up"] == [0]


def test_an_object_seen_once_is_looked_for_and_given_up_after_a_turn_and_a_half():
    c = explorer()
    c.step(perc(0, [obj(0, 2.0), obj(1, -4.0)]))
    c._finish()  # object 0 tried; object 1 is behind it now and out of view
    ticks = 0
    while not c.step(perc(1 + ticks, [])).done:
        ticks += 1
        assert ticks <= c.look_ticks, "it gives up looking"
    assert ticks == c.look_ticks - 1
    assert c.given_up == {1}
    # while looking it turns on the spot
    d = explorer()
    d.step(perc(0, [obj(0, 2.0), obj(1, -4.0)]))
    d._finish()
    assert d.step(perc(1, [])).motor == (0.0, 0.6)
    # seen again while looking: it is tried after all
    cmd = d.step(perc(2, [obj(1, 3.0)]))
    assert not cmd.done and d._target == 1 and d.given_up == set()


def test_a_watcher_is_done_from_the_start_and_one_that_sees_nothing_after_looking():
    assert explorer("w").step(perc(0, [obj(0, 1.0)])).done
    c = explorer()
    cmds = [c.step(perc(k, [])) for k in range(c.look_ticks + 1)]
    assert not cmds[0].done and cmds[-1].done
