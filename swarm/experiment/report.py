"""`swarm experiment report DIR`: runs.csv, episodes.csv, summary.json, plots and report.md.

Everything is rebuilt from what the output directory holds (`experiment.json`, each
condition's scenario and each run's `events.jsonl`, `status.jsonl`, `summary.json`), so a report
can be made again at any time, also while an experiment is still running. Finished runs count
in the statistics; failed runs are listed with their logs; runs not yet made are counted.
With `archives` (earlier report directories of the same experiment, swarm/experiment/archive.py)
their finished runs count for the (condition, seed) pairs this directory has not finished, so
the seeds of one experiment can be made over several sessions or machines and pooled.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from swarm import config as cfgmod
from swarm.errors import ConfigError
from swarm.experiment import archive, metrics, plots
from swarm.experiment.recognition import knowledge_sections
from swarm.experiment.runner import is_finished, run_path
from swarm.experiment.stats import Comparison, Estimate, mean_ci, welch
from swarm.rundir import SUMMARY, RunDir, read_jsonl

# per-run scalar metrics compared between conditions: key, name, which metric asks for it
SCALARS = [
    ("reward_per_s", "reward per robot-second", "reward_rate"),
    ("late_reward_per_s", "reward per robot-second over episodes 26-50", "reward_rate"),
    ("best_after_first", "share of the best base after a robot's first visit", "base_share"),
    ("best_first_ten", "share of the best base in a robot's first ten deliveries", "base_share"),
    ("mean_episode_time", "mean time per episode (s)", "time"),
    ("late_episode_time", "time per episode over episodes 25-30 (s)", "time"),
    ("homogeneity", "goal-choice homogeneity G(X)", "homogeneity"),
    ("drops", "grasps lost per run", "failures"),
    ("final_experience", "experience size at the end", "experience"),
    ("final_regions", "regions at the end", "regions"),
    ("holding_separation", "experience in regions >= 90 % holding or >= 90 % not, at the end",
     "regions"),
    ("final_merges", "merges of regions (simplification heuristic, §5.5.4)", "regions"),
    ("final_imitation_interactions", "interactions imported by imitation", "imitated"),
]
CURVES = {"time": "time", "reward_rate": "reward_rate", "homogeneity": "homogeneity",
          "failures": "drops", "experience": "experience", "regions": "regions",
          "imitated": "imitation_interactions"}


def task_start(sc: cfgmod.Scenario, robots: list[str]) -> dict[str, float]:
    """When each learning robot's task begins: after its affordance exploration phase, if any."""
    out = {}
    for r in robots:
        try:
            cfg = sc.robot(r)
        except ConfigError:  # a robot the scenario does not name: no phase
            continue
        if cfg.controller == "learning":
            out[r] = cfg.affordance.explore_seconds
    return out


def collect(out: Path, archives: Sequence[Path] = (), only: Sequence[str] = ()) -> dict:
    """Load every run of the experiment in `out`: episodes, totals, per-index series, failures;
    the pairs `out` has not finished from the first archive that has them (with `only`, of
    those conditions alone: the others' archived runs were made by code that computes them
    differently)."""
    rec_path = out / "experiment.json"
    if not rec_path.exists():
        raise ConfigError(f"{out} is not an experiment directory (no experiment.json); "
                          "run `swarm experiment run` first")
    rec = json.loads(rec_path.read_text())
    unknown = [c for c in only if c not in rec["conditions"]]
    if unknown:
        raise ConfigError(f"no condition {unknown[0]!r} in {out} (conditions: "
                          f"{', '.join(rec['conditions'])})")
    own_code = (rec.get("code") or {}).get("commit", "unknown")[:10]
    archived: dict[tuple[str, int], archive.ArchivedRun] = {}
    for a in archives:
        a_rec, a_runs = archive.load(Path(a))
        archive.check_compatible(rec, a_rec, Path(a))
        for key, run in a_runs.items():
            if not only or key[0] in only:
                archived.setdefault(key, run)
    seeds = sorted(set(rec["seeds"]) | {s for (cond, s) in archived if cond in rec["conditions"]})
    rec = {**rec, "seeds": seeds, "own_seeds": list(rec["seeds"]),
           "archives": [str(a) for a in archives]}
    data: dict = {"record": rec, "conditions": {}}
    for cond in rec["conditions"]:
        sc = cfgmod.load(out / "scenarios" / f"{cond}.toml")
        bases = [b.id for b in sc.world.bases]
        values = {b.id: b.value for b in sc.world.bases}
        c = {"scenario": sc, "bases": bases, "runs": [], "failed": [], "missing": []}
        for seed in seeds:
            rd = run_path(out, cond, seed)
            if not is_finished(rd) and (cond, seed) in archived:
                c["runs"].append(_archived_run(archived[(cond, seed)], rd, rec, bases, values))
                continue
            files = RunDir(rd)
            if is_finished(rd):
                summ = json.loads(files.summary.read_text())
                robots = list(summ["deliveries"]["per_robot"])
                statuses = read_jsonl(files.status)
                events = read_jsonl(files.events)
                eps = metrics.episodes(events, values, robots, statuses, task_start(sc, robots))
                totals = metrics.run_totals(eps, bases, robots, summ["sim_seconds"], values)
                for key in metrics.STATUS_KEYS:  # at the end of the run, mean over robots
                    last = {st["id"]: st["extra"][key] for st in statuses
                            if key in st.get("extra", {})}
                    totals[f"final_{key}"] = (sum(last.values()) / len(last) if last
                                              else math.nan)
                totals["holding_separation"] = _holding_separation(rd, sc)
                # deliveries per robot from the world's events (summaries of one-process runs
                # made before 2026-12-22 counted one short when the run ended on a delivery)
                per_robot = dict.fromkeys(robots, 0)
                for e in events:
                    if e.get("kind") == "delivered" and e.get("robot") in per_robot:
                        per_robot[e["robot"]] += 1
                short = (rec.get("episodes") is not None and
                         min(per_robot.values(), default=0) < rec["episodes"])
                if rec.get("until_explored"):  # the cap, not the rule, ended it
                    end = next((e for e in reversed(events) if e.get("kind") == "end"), {})
                    short = not (end.get("detail") or {}).get("explored")
                c["runs"].append({"seed": seed, "dir": rd, "summary": summ, "episodes": eps,
                                  "totals": totals, "per_index": metrics.per_index(eps, bases),
                                  "short": short, "robots": robots, "code": own_code,
                                  "archived": False})
            elif files.failed.exists():
                c["failed"].append({"seed": seed, **json.loads(files.failed.read_text())})
            else:
                c["missing"].append(seed)
        data["conditions"][cond] = c
    return data


def _holding_separation(rd: Path, sc: cfgmod.Scenario) -> float:
    """`metrics.holding_separation` of each learner's strategy at the end (its knowledge
    checkpoint), the mean over learners; nan where holding is not in the observation."""
    shares = []
    if not RunDir(rd).knowledge_dir.is_dir():
        return math.nan
    for rid, strategies in knowledge_sections(rd, "strategies").items():
        try:
            robot = sc.robot(rid)
        except ConfigError:
            continue
        dim = metrics.holding_dimension(sc.motivation.drive, robot.held_observation == "zero")
        if dim is None or not strategies:
            continue
        s = strategies[0]
        obs = np.asarray(s["experience"]["observations"], dtype=float).reshape(-1, s["obs_dim"])
        shares.append(metrics.holding_separation(obs, np.asarray(s["labels"]), dim))
    shares = [x for x in shares if not math.isnan(x)]
    return sum(shares) / len(shares) if shares else math.nan


def _archived_run(a: archive.ArchivedRun, rd: Path, rec: dict, bases: list[str],
                  values: dict[str, float]) -> dict:
    """A run of an archive in the shape of `collect`'s runs."""
    totals = metrics.run_totals(a.episodes, bases, a.robots, a.summary["sim_seconds"], values)
    totals.update({f"final_{k}": v for k, v in a.finals.items()})
    totals["holding_separation"] = a.holding_separation
    per = a.summary["deliveries"]["per_robot"]
    short = a.capped if a.capped is not None else (
        rec.get("episodes") is not None and min(per.values(), default=0) < rec["episodes"])
    return {"seed": a.seed, "dir": rd, "summary": a.summary, "episodes": a.episodes,
            "totals": totals, "per_index": metrics.per_index(a.episodes, bases), "short": short,
            "robots": a.robots, "code": a.code, "archived": True,
            "approximate_finals": a.approximate_finals}


def _max_index(data: dict) -> int:
    rec = data["record"]
    if rec.get("max_episode_index"):
        return int(rec["max_episode_index"])
    reached = sorted(len(r["per_index"]["index"]) for c in data["conditions"].values()
                     for r in c["runs"])
    return reached[len(reached) // 2] if reached else 0  # the median run's last episode


def _series(runs: list[dict], key: str, k: int) -> list[Estimate]:
    out = []
    for i in range(k):
        vals = [r["per_index"][key][i] for r in runs if i < len(r["per_index"][key])]
        out.append(mean_ci(vals))
    return out


def _est(e: Estimate) -> dict:
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(e).items()}


def _sentence(name: str, a: str, b: str, c: Comparison) -> str:
    if math.isnan(c.p):
        return (f"**{name}**: {a} {c.a.text()} vs {b} {c.b.text()}; too few finished runs "
                "for a test.")
    if math.isnan(c.df):  # neither condition has any spread
        same = "equal" if c.diff == 0 else "different"
        return (f"**{name}**: {a} {c.a.text()} vs {b} {c.b.text()}; every run gave the same "
                f"value within each condition, and the conditions are {same} "
                f"(difference {c.diff:.3g}).")
    verdict = "significant" if c.significant else "not significant"
    return (f"**{name}**: {a} {c.a.text()} vs {b} {c.b.text()}; difference {a} − {b} = "
            f"{c.diff:.3g} [{c.lo:.3g}, {c.hi:.3g}], Welch t = {c.t:.3g}, df = {c.df:.3g}, "
            f"p = {c.p:.2g} ({verdict} at the 5 % level).")


def build(out: Path, archives: Sequence[Path] = (), only: Sequence[str] = ()) -> dict:
    """Write every output of the report into `out`; returns summary.json's content."""
    data = collect(out, archives, only)
    rec = data["record"]
    conds = data["conditions"]
    k = _max_index(data)
    plot_dir = out / "plots"
    plot_dir.mkdir(exist_ok=True)

    # ---- CSV files
    extra_keys = sorted({key for c in conds.values() for r in c["runs"] for e in r["episodes"]
                         for key in e.extra})
    with open(out / "episodes.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["condition", "seed", "robot", "episode", "start", "end", "duration", "base",
                    "reward", "reward_rate", "drops", "late", *extra_keys])
        for cond, c in conds.items():
            for r in c["runs"]:
                for e in r["episodes"]:
                    w.writerow([cond, r["seed"], e.robot, e.index, e.start, e.end,
                                round(e.duration, 6), e.base, e.reward, round(e.reward_rate, 6),
                                e.drops, e.late, *[e.extra.get(x, "") for x in extra_keys]])
    all_bases = list(dict.fromkeys(b for c in conds.values() for b in c["bases"]))
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.writer(f)
        total_keys = ["deliveries", "reward", "reward_per_s", "late_reward_per_s",
                      "best_after_first", "best_first_ten", "mean_episode_time", "homogeneity", "drops",
                      "holding_separation",
                      *[f"share_{b}" for b in all_bases]]
        # the columns after "log" let a later report count these runs (archive.py)
        run_keys = ["engine", "code", "capped", "robots", *archive.FINAL_COLUMNS]
        w.writerow(["condition", "seed", "status", "sim_seconds", "wall_seconds", "rtf",
                    "late_commands", "restarts", *total_keys, "log", *run_keys])
        blank = [""] * len(run_keys)
        for cond, c in conds.items():
            for r in c["runs"]:
                s = r["summary"]
                finals = ["" if r.get("approximate_finals") else r["totals"].get(x, "")
                          for x in archive.FINAL_COLUMNS]
                w.writerow([cond, r["seed"], "finished", s["sim_seconds"], s["wall_seconds"],
                            s["rtf"], s["late_commands"]["total"], sum(s["restarts"].values()),
                            *[r["totals"].get(x, "") for x in total_keys], "",
                            s.get("engine", "fleet"), r["code"], int(bool(r["short"])),
                            " ".join(r["robots"]), *finals])
            for fl in c["failed"]:
                w.writerow([cond, fl["seed"], "failed", *[""] * (5 + len(total_keys)), fl["log"],
                            *blank])
            for seed in c["missing"]:
                w.writerow([cond, seed, "not run", *[""] * (5 + len(total_keys)), "", *blank])

    # ---- aggregation
    summary: dict = {"experiment": rec["name"], "episodes_shown": k, "conditions": {},
                     "comparisons": {}}
    curves: dict[str, dict[str, list[Estimate]]] = {m: {} for m in CURVES}
    shares: dict[str, dict[str, list[Estimate]]] = {}
    for cond, c in conds.items():
        runs = c["runs"]
        # .get: a run without bases (§9.7's explorations) has no best base to measure
        per_metric = {key: _est(mean_ci([r["totals"].get(key, math.nan) for r in runs]))
                      for key, _, _ in SCALARS}
        for b in c["bases"]:
            per_metric[f"share_{b}"] = _est(mean_ci([r["totals"][f"share_{b}"] for r in runs]))
        for m, key in CURVES.items():
            curves[m][cond] = _series(runs, key, k)
        shares[cond] = {b: _series(runs, f"share_{b}", k) for b in c["bases"]}
        summary["conditions"][cond] = {
            "finished": len(runs), "failed": len(c["failed"]), "not_run": len(c["missing"]),
            "metrics": per_metric,
            "per_episode": {m: [_est(e) for e in curves[m][cond]] for m in CURVES},
            "base_share_per_episode": {b: [_est(e) for e in s] for b, s in shares[cond].items()},
        }
    sentences = []
    best_base = None
    if rec.get("compare"):
        a, b = rec["compare"]
        ca, cb = conds[a], conds[b]
        scen = ca["scenario"]
        best_base = max(scen.world.bases, key=lambda x: x.value).id if scen.world.bases else None
        rows = [(key, name) for key, name, metric in SCALARS if metric in rec["metrics"]]
        if best_base and "base_share" in rec["metrics"]:
            rows.append((f"share_{best_base}", f"share of objects to the {best_base} base"))
        for key, name in rows:
            comp = welch([r["totals"][key] for r in ca["runs"]],
                         [r["totals"][key] for r in cb["runs"]])
            summary["comparisons"][key] = {
                "a": a, "b": b, "diff": comp.diff, "lo": comp.lo, "hi": comp.hi, "t": comp.t,
                "df": comp.df, "p": comp.p, "a_estimate": _est(comp.a),
                "b_estimate": _est(comp.b)}
            sentences.append(_sentence(name, a, b, comp))

    # ---- plots
    made = []
    missing_data = []
    for m in rec["plots"]:
        if m in CURVES and not any(e.n for series in curves[m].values() for e in series):
            missing_data.append(m)  # e.g. regions with the scripted controller
        elif m in CURVES:
            made.append((m, plots.curve(plot_dir / f"{m}.png", m, curves[m])))
        elif m == "base_share":
            colours = {b.id: b.colour for c in conds.values() for b in c["scenario"].world.bases}
            made.append((m, plots.base_shares(plot_dir / "base_share.png", shares, colours)))
        elif m in _FROM_RUNS:  # pictures drawn from the saved runs, if any run has the data
            drawn = _FROM_RUNS[m](out, conds, plot_dir / f"{m}.png")
            if drawn:
                made.append((m, drawn))
            else:
                missing_data.append(m)
    summary["plots"] = {m: str(p.relative_to(out)) for m, p in made}
    summary["plots_without_data"] = missing_data
    (out / SUMMARY).write_text(json.dumps(_clean(summary), indent=2, allow_nan=False))
    (out / "report.md").write_text(_markdown(rec, conds, summary, sentences, made, out, k,
                                             missing_data))
    return summary


def _clean(o):
    """JSON-safe copy: NaN and infinities become null."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _skill_map(out: Path, conds: dict, path: Path) -> Path | None:
    """Fig. 7.5 from the checkpoint of the first run (by condition, seed) with learned skills."""
    from swarm.experiment.skill_map import skill_map

    for cond, c in conds.items():
        for r in sorted(c["runs"], key=lambda r: r["seed"]):
            for knowledge in RunDir(run_path(out, cond, r["seed"])).checkpoints():
                drawn = skill_map(knowledge, path)
                if drawn:
                    return drawn
    return None


def _models(out: Path, conds: dict, path: Path) -> Path | None:
    """§7.4's model switching over the runs with learned skills (all conditions together)."""
    from swarm.experiment.skill_map import model_plot, model_shares

    files = [f for cond, c in conds.items() for r in c["runs"]
             for f in [RunDir(run_path(out, cond, r["seed"])).status] if f.exists()]
    shares = model_shares(files)
    return model_plot(shares, path) if shares else None


_FROM_RUNS = {"skill_map": _skill_map, "models": _models}


def _markdown(rec, conds, summary, sentences, made, out: Path, k: int,
              missing_data: list[str]) -> str:
    stop = (f"{rec['sim_seconds']:g} simulated seconds per run" if rec.get("sim_seconds")
            else f"every explorer has tried every object it can reach (at most "
                 f"{rec['max_sim_seconds']:g} s)" if rec.get("until_explored")
            else f"{rec['episodes']} deliveries per robot (at most {rec['max_sim_seconds']:g} s)")
    lines = [f"# Experiment {rec['name']}", ""]
    if rec.get("description"):
        lines += [rec["description"], ""]
    engines = sorted({r["summary"].get("engine", "fleet") for c in conds.values() for r in c["runs"]})
    how = {"inproc": "the world and every robot in one process (the fleet's events)",
           "fleet": "every robot its own process",
           "archived": "archived runs whose table does not name the engine"}
    ran = "; ".join(how.get(e, e) for e in engines) or "no run finished"
    code = rec.get("code")
    code_text = (f" Code: `{code['commit'][:10]}`" + (f" with uncommitted changes `{code['changes']}`"
                                                 if code.get("changes") else "")
            + (" (resumed with other code: --mixed-code)" if code.get("mixed") else "") + "."
            if code else "")
    lines += [
        f"Scenario `{Path(rec['scenario']).name}`, seeds {_seed_text(rec['seeds'])}, stop rule: "
        f"{stop}; lockstep, {ran}. Means over seeds with 95 % Student-t "
        f"confidence intervals in brackets; comparisons by Welch's t-test.{code_text}", "",
        *_pooled_text(rec, conds),
        "| condition | overrides | finished | failed | not run |", "|---|---|---:|---:|---:|"]
    for cond, c in conds.items():
        ov = ", ".join(f"`{k_} = {json.dumps(v)}`" for k_, v in rec["conditions"][cond].items())
        lines.append(f"| {cond} | {ov or '(none)'} | {len(c['runs'])} | {len(c['failed'])} | "
                     f"{len(c['missing'])} |")
    short = [(cond, r) for cond, c in conds.items() for r in c["runs"] if r.get("short")]
    if short and rec.get("until_explored"):
        lines += ["", f"Runs that reached the time cap ({rec['max_sim_seconds']:g} s) before every "
                  "explorer had tried every object it can reach (in the statistics as they are):", ""]
        lines += [f"- {cond}, seed {r['seed']}" for cond, r in short]
    elif short:
        lines += ["", f"Runs that reached the time cap ({rec['max_sim_seconds']:g} s) before "
                  f"every robot had {rec['episodes']} deliveries (in the statistics with the "
                  "episodes they made):", ""]
        for cond, r in short:
            per = r["summary"]["deliveries"]["per_robot"]
            lines.append(f"- {cond}, seed {r['seed']}: deliveries "
                         + ", ".join(f"{k} {v}" for k, v in per.items()))
    failed = [(cond, fl) for cond, c in conds.items() for fl in c["failed"]]
    if failed:
        lines += ["", "Failed runs (not in the statistics):", ""]
        for cond, fl in failed:
            lines.append(f"- {cond}, seed {fl['seed']}: exit code {fl['exit_code']}, "
                         f"\"{fl['last_line']}\" — log `{fl['log']}`")
    lines += ["", "## Results", ""]
    if sentences:
        lines += [f"- {s}" for s in sentences] + [""]
    header = "| metric | " + " | ".join(conds) + " |"
    lines += [header, "|---|" + "---|" * len(conds)]
    names = {key: name for key, name, _ in SCALARS}
    keys = [key for key, _, metric in SCALARS if metric in rec["metrics"]]
    if "base_share" in rec["metrics"]:
        keys += [f"share_{b}" for b in next(iter(conds.values()))["bases"]]
    for key in keys:
        row = [names.get(key, key.replace("share_", "share of objects to ") + " base")]
        for cond in conds:
            e = summary["conditions"][cond]["metrics"].get(key)
            row.append(Estimate(**{x: (math.nan if v is None else v) for x, v in e.items()}).text()
                       if e else "n/a")
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", f"Per-episode curves show episodes 1 to {k}; a point is the mean over the seeds "
              "whose robots reached that episode.", ""]
    for metric, path in made:
        lines += [f"### {plots.LABELS.get(metric, ('', metric.replace('_', ' ')))[1]}", "",
                  f"![{metric}]({path.relative_to(out)})", ""]
        th = rec.get("thesis", {}).get(metric)
        if th:
            lines += [f"Thesis, {th.get('figure', '')}: {th.get('text', '')}", ""]
    for metric in missing_data:
        if metric == "skill_map":
            lines += ["No picture of the learned skill: no run's checkpoint holds the skill "
                      "'decrease angle(object)'.", ""]
            continue
        if metric == "models":
            lines += ["No model plot: no robot of these runs learned its skills.", ""]
            continue
        lines += [f"No plot of `{metric}`: no robot of these runs published it in its status "
                  "(the scripted controller has no experience or regions).", ""]
    return "\n".join(lines)


def _pooled_text(rec: dict, conds: dict) -> list[str]:
    """Which runs came from archives (earlier reports' tables), with the code of each group."""
    if not any(r["archived"] for c in conds.values() for r in c["runs"]):
        return []
    groups: dict[tuple[str, str], list[int]] = {}
    for cond, c in conds.items():
        for r in c["runs"]:
            where = "archived" if r["archived"] else "run here"
            groups.setdefault((cond, f"{where}, code `{r['code']}`"), []).append(r["seed"])
    lines = ["Pooled runs (archives: " + ", ".join(f"`{a}`" for a in rec["archives"])
             + "; an archived run is rebuilt from its report's runs.csv and episodes.csv):", ""]
    lines += [f"- {cond}, {how}: seeds {_seed_text(sorted(seeds))}"
              for (cond, how), seeds in groups.items()]
    if any(r.get("approximate_finals") for c in conds.values() for r in c["runs"]):
        lines += ["", "The end-of-run status (experience, regions, merges, imported interactions) "
                  "of archived runs whose table predates its columns is each robot's status at "
                  "its last delivery."]
    return [*lines, ""]


def _seed_text(seeds: list[int]) -> str:
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]} ({len(seeds)})"
    return ", ".join(map(str, seeds))
