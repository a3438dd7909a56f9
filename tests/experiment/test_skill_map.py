"""Fig. 7.5's picture from a checkpoint: the turn rate chosen by "decrease angle(object)"."""

from __future__ import annotations

import json

import numpy as np

from swarm.experiment.skill_map import commands, skill_map
from tests.skill.test_layer import babble


def test_skill_map_turns_towards_the_object(tmp_path):
    layer, _, _ = babble(seed=1)
    angles, distances, forward, turn = commands(layer, n=12)
    assert turn.shape == forward.shape == (12, 12) and np.all(np.isfinite(turn))
    # object clearly left / right of the heading; near +-pi (behind) either turn is right
    side = (np.abs(angles) > 0.3) & (np.abs(angles) < np.pi - 0.3)
    left, right = side & (angles > 0), side & (angles < 0)
    assert np.mean(turn[:, left] > 0) > 0.8 and np.mean(turn[:, right] < 0) > 0.8
    knowledge = tmp_path / "r1.json"
    knowledge.write_text(json.dumps({"controller": {"skill_layer": layer.to_dict()}}))
    out = skill_map(knowledge, tmp_path / "map.png")
    assert out is not None and out.stat().st_size > 1000
    knowledge.write_text(json.dumps({"controller": {"strategies": []}}))
    assert skill_map(knowledge, tmp_path / "none.png") is None
