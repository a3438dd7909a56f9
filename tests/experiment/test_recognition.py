"""What imitating robots recognised (swarm/experiment/recognition.py): the lines `swarm imitation`
prints of a log and the entries it plots."""

from __future__ import annotations

import json

from swarm.experiment.recognition import last_recognitions, logs, recognition_lines


def _entry(demonstrator: str, t_end: float) -> dict:
    return {"demonstrator": demonstrator, "t_start": 0.1, "t_end": t_end, "imported": 1,
            "timeline": [[0.1, 3.5, "approach_object"], [3.5, 8.1, None], [8.1, t_end, "approach_platform"]],
            "traces": [[[0.1, 3.5, 0, "approach_object", 0]], [[8.1, t_end, 0, "approach_platform", 0]]]}


def test_a_log_reads_as_one_line_per_recognition(tmp_path):
    kdir = tmp_path / "knowledge"
    kdir.mkdir()
    log = [_entry("d", 17.46), _entry("e", 20.0)]
    (kdir / "i1.json").write_text(json.dumps({"robot": "i1", "controller": {"imitation": {"log": log}}}))
    (kdir / "d.json").write_text(json.dumps({"robot": "d", "controller": None}))
    found = logs(tmp_path)
    assert list(found) == ["i1"]
    head, lines = recognition_lines(found["i1"])
    assert head == "2 recognitions"
    assert lines == ["  d 0.1-17.5 s, 2 traces, 1 imported: 0.1-3.5 approach_object, 3.5-8.1 ?, "
                     "8.1-17.5 approach_platform",
                     "  e 0.1-20.0 s, 2 traces, 1 imported: 0.1-3.5 approach_object, 3.5-8.1 ?, "
                     "8.1-20.0 approach_platform"]
    assert recognition_lines([]) == ("0 recognitions", [])


def test_the_plot_shows_each_observers_last_stretch_of_one_demonstrator():
    found = {"i1": [_entry("d", 10.0), _entry("e", 30.0), _entry("d", 20.0)], "i2": [_entry("d", 15.0)],
             "i3": []}
    who, last = last_recognitions(found)
    assert who == "e" and last == {"i1": found["i1"][1]}, "the newest recognition's demonstrator"
    who, last = last_recognitions(found, "d")
    assert who == "d" and last == {"i1": found["i1"][2], "i2": found["i2"][0]}
    assert last_recognitions(found, "nobody") == ("nobody", {})
    assert last_recognitions({"i3": []}) == (None, {})
