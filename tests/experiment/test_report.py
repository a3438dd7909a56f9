"""The report on synthetic run directories: statistics from finished runs, failures listed."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from swarm.errors import ConfigError
from swarm.experiment import report, runner, spec

ROOT = Path(__file__).resolve().parents[2]


def fake_run(rd: Path, deliveries: list[tuple[float, str, str]], sim_seconds: float) -> None:
    rd.mkdir(parents=True)
    robots = ["r1", "r2", "r3", "r4", "b1", "b2"]
    lines = [{"kind": "start", "tick": 0, "t": 0.0, "robot": "", "object": -1, "base": "",
              "detail": {}, "wall": 1.0}]
    for t, robot, base in deliveries:
        lines.append({"kind": "delivered", "tick": int(t * 10), "t": t, "robot": robot,
                      "object": 0, "base": base, "detail": {}, "wall": 2.0})
    (rd / "events.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    per_robot = {r: sum(1 for _, rr, _ in deliveries if rr == r) for r in robots}
    (rd / "summary.json").write_text(json.dumps({
        "completed": True, "sim_seconds": sim_seconds, "wall_seconds": 1.0, "rtf": sim_seconds,
        "late_commands": {"total": 0}, "restarts": {r: 0 for r in robots},
        "deliveries": {"per_robot": per_robot}}))


def test_report_on_synthetic_runs(tmp_path):
    exp = spec.load(ROOT / "configs/experiments/ctf3-nearest-vs-best.toml").with_seeds(3)
    out = tmp_path / "out"
    runner.prepare(exp, out)
    fake_run(runner.run_path(out, "best", 1), [(10.0, "r1", "black"), (30.0, "r1", "black")], 60)
    fake_run(runner.run_path(out, "best", 2), [(20.0, "r2", "black")], 60)
    fake_run(runner.run_path(out, "nearest", 1), [(5.0, "r1", "red"), (6.0, "r2", "yellow")], 60)
    fake_run(runner.run_path(out, "nearest", 2), [(8.0, "r3", "red")], 60)
    failed = runner.run_path(out, "nearest", 3)
    failed.mkdir(parents=True)
    (failed / "failed.json").write_text(json.dumps({
        "condition": "nearest", "seed": 3, "exit_code": 1, "last_line": "failure: boom",
        "log": str(failed / "up.log"), "logs": str(failed / "logs")}))

    s = report.build(out)
    best, nearest = s["conditions"]["best"], s["conditions"]["nearest"]
    assert (best["finished"], best["failed"], best["not_run"]) == (2, 0, 1)
    assert (nearest["finished"], nearest["failed"], nearest["not_run"]) == (2, 1, 0)
    # reward per robot-second: best (20,000 and 10,000 over 6 robots x 60 s), nearest (40, 20)
    assert best["metrics"]["reward_per_s"]["mean"] == pytest.approx(15000 / 360)
    assert nearest["metrics"]["reward_per_s"]["mean"] == pytest.approx(30 / 360)
    assert nearest["metrics"]["homogeneity"]["mean"] == pytest.approx(
        (1 - 0.6309297535714574 + 1.0) / 2)  # G of {red, yellow}, then of {red}
    assert s["comparisons"]["share_black"]["diff"] == pytest.approx(1.0)
    with open(out / "runs.csv") as f:
        rows = {(r["condition"], r["seed"]): r for r in csv.DictReader(f)}
    assert rows[("nearest", "3")]["status"] == "failed"
    assert rows[("nearest", "3")]["log"].endswith("up.log")
    assert rows[("best", "3")]["status"] == "not run"
    md = (out / "report.md").read_text()
    assert "nearest, seed 3: exit code 1, \"failure: boom\"" in md
    assert "Thesis, Figs. 8.14, 8.15" in md
    assert s["plots_without_data"] == [] and "plots/failures.png" in md
    json.loads((out / "summary.json").read_text(), parse_constant=pytest.fail)  # no NaN


def test_report_needs_an_experiment_directory(tmp_path):
    with pytest.raises(ConfigError, match="not an experiment directory"):
        report.build(tmp_path)


def test_imitation_experiment_reports_imported_interactions(tmp_path):
    exp = spec.load(ROOT / "configs/experiments/ch8_three_bases.toml").with_seeds(2)
    out = tmp_path / "out"
    runner.prepare(exp, out)
    for cond, imported in (("imitation", 30.0), ("alone", None)):
        for seed in (1, 2):
            rd = runner.run_path(out, cond, seed)
            fake_run(rd, [(10.0, "r1", "black"), (30.0, "r1", "red")], 60)
            extra = {"experience": 50.0, "regions": 4.0}
            if imported is not None:
                extra["imitation_interactions"] = imported + seed
            (rd / "status.jsonl").write_text("".join(
                json.dumps({"id": r, "t": 25.0, "extra": extra}) + "\n" for r in ("r1", "r2")))
    s = report.build(out)
    got = s["conditions"]["imitation"]["metrics"]["final_imitation_interactions"]
    assert got["mean"] == pytest.approx(31.5) and got["n"] == 2
    md = (out / "report.md").read_text()
    assert "interactions imported by imitation" in md and "plots/imitated.png" in md


def test_an_exploration_that_hit_the_cap_is_named(tmp_path):
    exp = spec.load(ROOT / "configs/experiments/ch9_selection.toml").with_seeds(2)
    out = tmp_path / "out"
    runner.prepare(exp, out)
    for seed, explored, t in ((1, 1.0, 370.2), (2, 0.0, exp.max_sim_seconds)):
        rd = runner.run_path(out, "explore", seed)
        rd.mkdir(parents=True)
        evs = [{"kind": "start", "tick": 0, "t": 0.0, "robot": "", "object": -1, "base": "", "detail": {},
                "wall": 1.0},
               {"kind": "end", "tick": int(t * 10), "t": t, "robot": "", "object": -1, "base": "",
                "detail": {"explored": explored}, "wall": 2.0}]
        (rd / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in evs))
        (rd / "summary.json").write_text(json.dumps({
            "completed": True, "sim_seconds": t, "wall_seconds": 1.0, "rtf": t,
            "late_commands": {"total": 0}, "restarts": {r: 0 for r in ("r1", "r2", "r3")},
            "deliveries": {"per_robot": {r: 0 for r in ("r1", "r2", "r3")}}}))
    report.build(out)
    md = (out / "report.md").read_text()
    assert "stop rule: every explorer has tried every object it can reach (at most 1800 s)" in md
    assert "before every explorer had tried every object it can reach" in md
    assert "- explore, seed 2" in md and "- explore, seed 1" not in md


def _three_base_runs(out: Path, seeds: tuple[int, ...]) -> None:
    for cond in ("imitation", "alone"):
        for seed in seeds:
            rd = runner.run_path(out, cond, seed)
            fake_run(rd, [(10.0 * seed, "r1", "black"), (30.0 + seed, "r2", "red"),
                          (40.0, "r1", "yellow" if cond == "alone" else "black")], 60)
            (rd / "status.jsonl").write_text("".join(
                json.dumps({"id": r, "t": t, "extra": {"experience": 40.0 + seed + t,
                                                       "regions": regions, "merges": 0.0}}) + "\n"
                for t, regions in ((5.0, 2.0), (55.0, 3.0)) for r in ("r1", "r2")))
            # r1's strategy at the end: §8.6's observation, d_q = 0 while holding; region 0
            # holding only, region 1 mixed (seed holding rows of 4): 4 of 4 + seed rows pure
            obs = [[0.0, 1.0, 0.0]] * 4 + [[1.0, 1.0, 0.0]] * 4 + [[0.0, 1.0, 0.0]] * seed
            (rd / "knowledge").mkdir()
            (rd / "knowledge" / "r1.json").write_text(json.dumps({"robot": "r1", "controller": {
                "strategies": [{"obs_dim": 3, "experience": {"observations": obs},
                                "labels": [0] * 4 + [1] * (4 + seed)}]}}))


def test_an_archive_pools_an_earlier_reports_runs(tmp_path):
    exp = spec.load(ROOT / "configs/experiments/ch8_three_bases.toml").with_seeds(4)
    whole, first, rest = tmp_path / "whole", tmp_path / "first", tmp_path / "rest"
    for out, seeds in ((whole, (1, 2, 3, 4)), (first, (1, 2)), (rest, (3, 4))):
        runner.prepare(exp, out)
        _three_base_runs(out, seeds)
    expected = report.build(whole)
    report.build(first)
    kept = tmp_path / "docs"  # what a results directory keeps: the tables, not the runs
    kept.mkdir()
    for name in ("experiment.json", "runs.csv", "episodes.csv"):
        (kept / name).write_bytes((first / name).read_bytes())
    got = report.build(rest, [kept])
    for cond in ("imitation", "alone"):
        want, have = expected["conditions"][cond], got["conditions"][cond]
        assert (have["finished"], have["not_run"]) == (4, 0)
        assert have["metrics"] == want["metrics"]  # finals too: runs.csv carries them now
        assert have["metrics"]["holding_separation"]["n"] == 4  # region 1 is mixed: 4 of 4 + seed
        assert have["metrics"]["holding_separation"]["mean"] == pytest.approx(
            sum(4 / (8 + s) for s in (1, 2, 3, 4)) / 4)
        assert have["per_episode"] == want["per_episode"]
    saved = [json.loads((d / "summary.json").read_text()) for d in (whole, rest)]
    assert saved[0]["comparisons"] == saved[1]["comparisons"]  # (NaN saved as null)
    md = (rest / "report.md").read_text()
    assert "- imitation, archived, code" in md and "seeds 1–2 (2)" in md
    assert "seeds 3–4 (2)" in md and "status at its last delivery" not in md
    # the pooled tables can themselves be archived: the seeds of four sessions in one table
    with open(rest / "runs.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "finished"]
    assert len(rows) == 8 and {r["robots"] for r in rows} == {"r1 r2 r3 r4 b1 b2"}


def test_an_older_table_without_end_status_is_approximated_and_said(tmp_path):
    exp = spec.load(ROOT / "configs/experiments/ch8_three_bases.toml").with_seeds(2)
    first, rest = tmp_path / "first", tmp_path / "rest"
    for out, seeds in ((first, (1,)), (rest, (2,))):
        runner.prepare(exp, out)
        _three_base_runs(out, seeds)
    report.build(first)
    with open(first / "runs.csv") as f:  # the columns of a report made before the archive
        rows = list(csv.DictReader(f))
    old = [k for k in rows[0] if not k.startswith("final_") and k not in ("robots", "capped")]
    with open(first / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, old, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    got = report.build(rest, [first])
    regions = got["conditions"]["alone"]["metrics"]["final_regions"]
    # seed 1: each robot's status at its last delivery (2 regions), seed 2: at the end (3)
    assert (regions["n"], regions["mean"]) == (2, 2.5)
    assert "status at its last delivery" in (rest / "report.md").read_text()


def test_an_archive_of_another_experiment_is_refused(tmp_path):
    a = spec.load(ROOT / "configs/experiments/ch8_three_bases.toml").with_seeds(1)
    b = spec.load(ROOT / "configs/experiments/ctf3-nearest-vs-best.toml").with_seeds(1)
    out, other = tmp_path / "out", tmp_path / "other"
    runner.prepare(a, out)
    runner.prepare(b, other)
    report.build(other)
    with pytest.raises(ConfigError, match="experiment 'ctf3-nearest-vs-best', not 'ch8-three-bases'"):
        report.build(out, [other])
    with pytest.raises(ConfigError, match="no experiment.json"):
        report.build(out, [tmp_path / "nowhere"])


def test_an_archive_can_lend_one_condition_only(tmp_path):
    """After a change to what imitation computes, the robots alone of an earlier report still
    count; its imitation runs must not."""
    exp = spec.load(ROOT / "configs/experiments/ch8_three_bases.toml").with_seeds(4)
    first, rest = tmp_path / "first", tmp_path / "rest"
    for out, seeds in ((first, (1, 2)), (rest, (3, 4))):
        runner.prepare(exp, out)
        _three_base_runs(out, seeds)
    report.build(first)
    got = report.build(rest, [first], only=["alone"])
    assert got["conditions"]["alone"]["finished"] == 4
    assert got["conditions"]["imitation"]["finished"] == 2
    with pytest.raises(ConfigError, match="no condition 'alon' in"):
        report.build(rest, [first], only=["alon"])
