"""Trace one ctf1 run (manual or learned skills) tick by tick and per strategy decision.

usage: trace.py EXPERIMENT_TOML CONDITION SEED OUTPREFIX [EPISODES] [MAX_SIM_SECONDS]

Writes OUTPREFIX.ticks.csv (one row per tick), OUTPREFIX.acts.jsonl (one row per finished SMDP
action, with how it was chosen and, for learned skills, the skill layer's run at its end) and
OUTPREFIX.events.jsonl (world events). It wraps the controller's and the skill layer's methods
(a debugging tool: it follows their names, not a public interface). Run it from the checkout
whose code made the run, e.g. `PYTHONPATH=. .venv/bin/python tools/ch7/trace.py
configs/experiments/ch7_round_rear.toml learned_satisfied_only 11 /tmp/A11`; then
`tools/ch7/analyse.py /tmp/A11 --from 25 --to 30` decomposes the pushes.
"""

import csv
import json
import math
import sys

from swarm.experiment import spec as exspec
from swarm.fleet import inproc

exp, cond, seed, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
episodes = int(sys.argv[5]) if len(sys.argv) > 5 else 30
cap = float(sys.argv[6]) if len(sys.argv) > 6 else 20000.0


ex = exspec.load(exp)
sc = next(c.scenario for c in ex.conditions if c.name == cond)

acts = open(out + ".acts.jsonl", "w")
tickf = open(out + ".ticks.csv", "w", newline="")
tw = csv.writer(tickf)
tw.writerow(
    ["t", "action", "state", "gripper", "obj_x", "obj_y", "obj_d", "wall_t", "bump", "m0", "m1", "v", "w"]
)
choice = {}  # last act(): explored flag, greedy action
runinfo = {}  # learned: skill-layer run info at its end
front = None


def attach(robot):
    global front
    ctl = robot.controller
    robot.config.morphology if hasattr(robot, "config") else None
    st = ctl.strategies[0]
    orig_act = st.act

    def act(o, rng, available=None):
        before = st._explored
        g = st.greedy_action(o)
        a = orig_act(o, rng, available)
        choice.clear()
        choice.update(
            explored=bool(st._explored - before),
            greedy=int(g),
            chosen=int(a),
            p_explore=float(st._explore_p),
            region=st.region(o),
        )
        return a

    st.act = act

    if ctl.learned is not None:
        layer = ctl.learned.layer
        orig_exec, orig_start = layer.execute, layer.start

        def start(action, percept, t):
            orig_start(action, percept, t)
            r = layer._running
            runinfo.clear()
            runinfo.update(
                t0=t,
                c_s=r.c_s,
                c_a=r.c_a,
                levels=None if r.levels is None else list(r.levels),
                hold=r.hold,
                ref={f"{k[0]}.{k[1]}": v for k, v in percept.items()},
                ended=None,
            )

        def execute(percept, t, deadline=None):
            motor, status = orig_exec(percept, t, deadline)
            r = layer._running
            if status != "running" and runinfo.get("ended") is None:
                known = all(k in percept for k in r.action.keys)
                runinfo["ended"] = dict(
                    t=t,
                    status=status,
                    W=r.action.W(r.ref, percept) if known else None,
                    errors=list(r.action.errors(r.ref, percept)) if known else None,
                    obj_d=percept.get(("object", "distance")),
                    obj_a=percept.get(("object", "angle")),
                    known=known,
                    timed_out=(t - r.t0 > layer.config.skill_time_limit),
                )
            return motor, status

        layer.execute, layer.start = execute, start

    def hook(d, rid=robot.id):
        d.pop("strategy")
        names = [s.name for s in ctl.skills]
        rec = {k: v for k, v in d.items() if k not in ("change",)}
        rec["action"] = names[d["a"]]
        rec["next_name"] = names[d["next"]]
        rec["choice_next"] = dict(choice)
        rec["run"] = (
            json.loads(json.dumps(runinfo_prev.get("v"), default=float)) if runinfo_prev.get("v") else None
        )
        rec["n_actions"] = len(names)
        acts.write(json.dumps(rec, default=float) + "\n")

    ctl.on_interaction = hook


runinfo_prev = {}


# the run info of the action that just ended must be saved before _start() of the next one
# overwrites it: wrap LearningController._start via the instance after construction.
def on_start(robot):
    attach(robot)
    ctl = robot.controller
    orig = ctl._start

    def _start(action, p):
        runinfo_prev["v"] = dict(runinfo) if runinfo else None
        runinfo_prev["choice"] = dict(choice)
        orig(action, p)

    ctl._start = _start


def on_tick(run, percs):
    rid = "r1"
    p = percs[rid]
    ctl = run.robots[rid].controller
    sim = run.sim
    name = ctl.skills[ctl._action].name if ctl._action is not None and ctl.phase == "task" else ""
    ox = oy = od = ""
    free = [o for o in p.objects]
    if free:
        o = min(free, key=lambda o: math.hypot(o.x, o.y))
        ox, oy, od = round(o.x, 3), round(o.y, 3), round(math.hypot(o.x, o.y), 3)
    c = run.commands[rid]
    tw.writerow(
        [
            round(p.t, 1),
            name,
            ctl.state(),
            p.self_state.gripper,
            ox,
            oy,
            od,
            round(float(sim._wall_time.max()), 1),
            int(p.self_state.bumper),
            round(c.motor[0], 2),
            round(c.motor[1], 2),
            round(p.self_state.v, 3),
            round(p.self_state.w, 3),
        ]
    )


run = inproc.run(sc, seed, sim_seconds=cap, episodes=episodes, on_start=on_start, on_tick=on_tick)
with open(out + ".events.jsonl", "w") as f:
    for e in run.events:
        f.write(
            json.dumps({"kind": e.kind, "t": e.t, "robot": e.robot, "base": e.base, "detail": e.detail})
            + "\n"
        )
acts.close()
tickf.close()
print("deliveries", len(run.deliveries()), "t", run.sim_seconds)
