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


def test_model_shares_average_the_rbf_share_per_time_bin(tmp_path):
    from swarm.experiment.skill_map import model_plot, model_shares

    def write(name, rows):
        path = tmp_path / name
        path.write_text("\n".join(json.dumps({"t": t, "extra": {"model_angle_rbf": k}})
                                  for t, k in rows) + "\nnot json\n")
        return path

    a = write("a.jsonl", [(0.0, -1.0), (10.0, 0.0), (20.0, 1.0), (110.0, 1.0)])
    b = write("b.jsonl", [(5.0, 0.0), (105.0, 0.0), (150.0, 0.0)])
    shares = model_shares([a, b], features=("angle", "distance"), bin_seconds=100.0)
    assert list(shares) == ["angle"]  # no run reported a distance model
    first, second = shares["angle"]
    assert (first.n, first.mean) == (2, 0.25)  # run a: 1 of 2 (the -1 does not count); b: 0
    assert (second.n, second.mean) == (2, 0.5)
    assert model_plot(shares, tmp_path / "m.png", 100.0).stat().st_size > 1000
