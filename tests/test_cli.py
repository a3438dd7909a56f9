"""CLI user errors: one line, exit code 2 (no fleet is started)."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from swarm.cli import app

CONFIGS = Path(__file__).parent.parent / "configs"
runner = CliRunner()


def one_line_error(result, fragment: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], lines


def test_missing_config():
    one_line_error(runner.invoke(app, ["up", "nope.toml"]), "config file not found: nope.toml")


def test_bad_config_value(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[world]\nclock = "fast"\n[[robots]]\nid = "r1"\n')
    one_line_error(runner.invoke(app, ["up", str(bad)]), "world.clock: 'fast' is not allowed")


def test_unknown_robot_id():
    one_line_error(runner.invoke(app, ["robot", str(CONFIGS / "ctf1.toml"), "--id", "r9"]),
                   "unknown robot id 'r9'")


def test_router_unreachable():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # bound but not listening: nobody answers
        result = runner.invoke(app, ["robot", str(CONFIGS / "ctf1.toml"), "--id", "r1",
                                     "--connect", f"tcp/127.0.0.1:{port}",
                                     "--connect-timeout", "0.5"])
    one_line_error(result, "router unreachable")


def test_port_in_use(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        result = runner.invoke(app, ["up", str(CONFIGS / "ctf1.toml"), "--listen",
                                     f"tcp/127.0.0.1:{port}", "--run-dir", str(tmp_path),
                                     "--quiet"])
    one_line_error(result, "address already in use")


def test_bad_endpoint_and_both_limits():
    one_line_error(runner.invoke(app, ["up", str(CONFIGS / "ctf1.toml"), "--listen", "7447"]),
                   "not a Zenoh locator")
    one_line_error(runner.invoke(app, ["up", str(CONFIGS / "ctf1.toml"), "--sim-seconds", "5",
                                       "--wall-seconds", "5"]), "either --sim-seconds")


def test_bad_bench_counts():
    one_line_error(runner.invoke(app, ["bench", "world", "--robots", "1,x"]), "--robots")
    one_line_error(runner.invoke(app, ["bench", "skill", "--ticks", "0"]), "--ticks")


def test_bench_skill_writes_its_figures(tmp_path):
    out = tmp_path / "skill.json"
    result = runner.invoke(app, ["bench", "skill", "--ticks", "20", "--cpu-time", "--json", str(out)])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert figures["ticks"] == 20 and figures["median_ms"] > 0 and figures["within_5pct"] >= 0.5


def test_bench_imitation_writes_its_figures(tmp_path):
    out = tmp_path / "imitation.json"
    result = runner.invoke(app, ["bench", "imitation", "--reps", "3", "--json", str(out)])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert (figures["window"], figures["regions"], figures["skills"]) == (200, 20, 8)
    assert figures["median_ms"] > 0 and figures["transitions_median"] >= 1
    one_line_error(runner.invoke(app, ["bench", "imitation", "--window", "1"]), "--window")


def test_bench_affordance_writes_its_figures(tmp_path):
    out = tmp_path / "affordance.json"
    result = runner.invoke(app, ["bench", "affordance", "--rows", "50", "--rows", "100", "--reps", "2",
                                 "--json", str(out)])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert [r["rows"] for r in figures["learn"]] == [50, 100]
    assert all(r["median_ms"] > 0 and r["iterations_median"] >= 1 for r in figures["learn"])
    assert figures["d_an_us"] > 0
    one_line_error(runner.invoke(app, ["bench", "affordance", "--unknown", "1.5"]), "--unknown")


def _affordance_knowledge(run_dir, seed: int = 0) -> None:
    """r1's table: r2 does what r1 does (one flip), r3 pushes nothing and lifts everything."""
    from swarm.affordance.table import AffordanceTable

    rng = np.random.default_rng(seed)
    t = AffordanceTable()
    for o in range(10):
        mine = (o % 2 == 0, o % 3 == 0, True, o % 2 == 0)
        for robot, values in (("r1", mine), ("r2", mine), ("r3", (True, True, False, False))):
            for a, v in zip(t.affordances, values):
                t.record(robot, o, a, bool(v) ^ (robot == "r2" and o == int(rng.integers(10))))
    t.record("r3", 0, "liftable", None)
    kdir = run_dir / "knowledge"
    kdir.mkdir(parents=True)
    (kdir / "r1.json").write_text(json.dumps({"robot": "r1", "controller": {"affordances": t.to_dict()}}))
    (kdir / "r2.json").write_text(json.dumps({"robot": "r2", "controller": None}))


def test_affordances_prints_tables_networks_and_distances(tmp_path):
    _affordance_knowledge(tmp_path)
    out = tmp_path / "d.json"
    result = runner.invoke(app, ["affordances", str(tmp_path), "--eta", "0.5", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "r3: 10 objects explored, 10 in the table, 1 tests unknown" in result.output
    d = json.loads(out.read_text())["r1"]
    assert d["r2"]["d_an"]["0.5"] < d["r3"]["d_an"]["0.5"]
    one_line_error(runner.invoke(app, ["affordances", str(tmp_path), "--robot", "r2"]), "--robot")
    one_line_error(runner.invoke(app, ["affordances", str(tmp_path), "--eta", "2"]), "--eta")
    one_line_error(runner.invoke(app, ["affordances", str(tmp_path), "--objects", "all"]), "--objects")
    own = runner.invoke(app, ["affordances", str(tmp_path), "--eta", "0.5", "--objects", "own"])
    assert own.exit_code == 0 and "D(r1, r3) on 10 / 10 objects (own)" in own.output


def test_experiment_affordances_reports_beside_tab_9_6(tmp_path):
    for seed in (1, 2):
        _affordance_knowledge(tmp_path / "runs" / "explore" / f"seed-{seed}", seed)
    result = runner.invoke(app, ["experiment", "affordances", str(tmp_path), "--robot", "r1"])
    assert result.exit_code == 0, result.output
    md = (tmp_path / "affordances.md").read_text()
    assert "| 0.5 | r1, r2 |" in md and "| 0.00 | 0.46 | 0.23 |" in md and "| 0.5 | 2 of 2 |" in md
    assert "## Rows in r1's table" in md and "## Learned structures" in md
    csv = (tmp_path / "affordances.csv").read_text().splitlines()
    assert csv[0].startswith("condition,seed,robot,objects,rows_me") and len(csv) == 1 + 2 * 2
    own = runner.invoke(app, ["experiment", "affordances", str(tmp_path), "--objects", "own"])
    assert own.exit_code == 0 and "(`--objects own`)" in (tmp_path / "affordances.md").read_text()
    missing = runner.invoke(app, ["experiment", "affordances", str(tmp_path / "none")])
    one_line_error(missing, "no finished runs")


def test_experiment_robustness_writes_report_csv_and_plot(tmp_path):
    for seed in (1, 2):
        _affordance_knowledge(tmp_path / "runs" / "explore" / f"seed-{seed}", seed)
    result = runner.invoke(app, ["experiment", "robustness", str(tmp_path), "--episodes", "8",
                                 "--repeats", "2", "--unknown", "0", "--unknown", "0.2"])
    assert result.exit_code == 0, result.output
    md = (tmp_path / "robustness.md").read_text()
    assert "| 1 |" in md and "20% unknown" in md and "random" in md
    assert (tmp_path / "robustness.png").stat().st_size > 1000
    assert len((tmp_path / "robustness.csv").read_text().splitlines()) == 1 + 8
    one_line_error(runner.invoke(app, ["experiment", "robustness", str(tmp_path), "--unknown", "1.5"]),
                   "--unknown")
    one_line_error(runner.invoke(app, ["experiment", "robustness", str(tmp_path), "--no-success", "x"]),
                   "--no-success")
    one_line_error(runner.invoke(app, ["experiment", "robustness", str(tmp_path), "--objects", "x"]),
                   "--objects")


def test_experiment_robustness_clustered_runs_fig_9_17_s_trials_by_default(tmp_path):
    from swarm.experiment.robustness import CLUSTERED_EPISODES

    assert CLUSTERED_EPISODES >= 65  # §9.7.4: "it takes over 65 trials"
    _affordance_knowledge(tmp_path / "runs" / "explore" / "seed-1", 1)
    result = runner.invoke(app, ["experiment", "robustness", str(tmp_path), "--clustered", "--repeats", "1",
                                 "--unknown", "0"])
    assert result.exit_code == 0, result.output
    assert len((tmp_path / "robustness.csv").read_text().splitlines()) == 1 + CLUSTERED_EPISODES


def test_imitation_prints_and_plots_what_observers_recognised(tmp_path):
    kdir = tmp_path / "knowledge"
    kdir.mkdir()
    entry = {"demonstrator": "d", "t_start": 0.1, "t_end": 17.5, "imported": 1,
             "timeline": [[0.1, 3.5, "approach_object"], [3.5, 8.1, None], [8.1, 17.0, "approach_platform"]],
             "traces": [[[0.1, 3.5, 0, "approach_object", 0]], [[8.1, 17.5, 0, "approach_platform", 0]]]}
    (kdir / "i1.json").write_text(json.dumps({"robot": "i1", "controller": {"imitation": {"log": [entry]}}}))
    (kdir / "d.json").write_text(json.dumps({"robot": "d", "controller": None}))
    png = tmp_path / "t.png"
    result = runner.invoke(app, ["imitation", str(tmp_path), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "i1: 1 recognitions" in result.output and "3.5-8.1 ?" in result.output
    assert png.stat().st_size > 1000
    one_line_error(runner.invoke(app, ["imitation", str(tmp_path), "--robot", "d"]), "--robot 'd'")
    one_line_error(runner.invoke(app, ["imitation", str(tmp_path / "nope")]), "no knowledge/")


def test_run_dir_with_a_run_is_refused(tmp_path):
    (tmp_path / "events.jsonl").write_text("")
    one_line_error(runner.invoke(app, ["up", str(CONFIGS / "ctf1.toml"), "--run-dir",
                                       str(tmp_path)]), "already holds a run")


def test_unreadable_inputs_are_one_line(tmp_path):
    one_line_error(runner.invoke(app, ["up", str(CONFIGS)]), "is a directory")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    one_line_error(runner.invoke(app, ["up", str(binary)]), "not a UTF-8 text file")
    afile = tmp_path / "afile"
    afile.write_text("")
    one_line_error(runner.invoke(app, ["up", str(CONFIGS / "ctf1.toml"), "--run-dir",
                                       str(afile)]), "cannot create it")


def test_robot_too_big_for_its_arena(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text('[world.arena]\nsize = [0.6, 0.6]\n[[robots]]\nid = "r1"\n')
    one_line_error(runner.invoke(app, ["up", str(cfg)]), "does not fit an arena of 0.6 x 0.6 m")


def test_a_signal_during_the_stop_it_asked_for_does_not_stop_again():
    """`_stop_on_signals`: SIGTERM arriving again while `stop` runs (a child gets PR_SET_PDEATHSIG
    once per exiting parent thread) returns at once instead of re-entering `stop`, whose
    `Event.set` would wait for the lock its interrupted call holds."""
    import signal

    from swarm.cli.process import _stop_on_signals

    calls = []

    def stop():
        calls.append(1)
        if len(calls) == 1:
            signal.raise_signal(signal.SIGTERM)  # handled before stop() returns

    old = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        _stop_on_signals(stop)
        signal.raise_signal(signal.SIGTERM)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    assert calls == [1]
