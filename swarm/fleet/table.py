"""The live table of `swarm up` and the table of `swarm status` (rich, CLI face only)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.table import Table

if TYPE_CHECKING:
    from swarm.fleet.supervisor import Supervisor


IMITATION = "imitation: seen / traces / imported"


def fleet_table(sup: Supervisor) -> Table:
    """One row per robot: alive, deliveries, controller state, ticks/s, late, restarts."""
    wall = sup.wall_now()
    rtf = sup.sim_t / wall if wall > 0 else 0.0
    title = (f"{sup.sc.scenario.name}  seed {sup.seed}  t = {sup.sim_t:7.1f} s  "
             f"rtf {rtf:5.1f}x  world {'up' if sup.world_alive else 'down'}  "
             f"router {sup.listen}")
    t = Table(title=title, title_justify="left")
    imitating = any(v.imitation for v in sup.views.values())
    cols = ["robot", "alive", "deliveries", "controller / state", "led", "ticks/s", "late", "restarts"]
    for col in cols + ([IMITATION] if imitating else []):
        t.add_column(col, justify="right" if col not in ("robot", "controller / state") else "left")
    for v in sup.views.values():
        alive = "[red]failed[/]" if v.failed else ("[green]yes[/]" if v.alive else "[yellow]no[/]")
        state = f"{v.controller or '-'} / {v.state}"
        t.add_row(v.id, alive, str(v.deliveries), state, f"{v.led:.4g}", f"{v.ticks_per_s:.0f}",
                  str(v.late), str(v.restarts), *([v.imitation or "-"] if imitating else []))
    per_base = "  ".join(f"{b}: {n}" for b, n in sorted(sup.per_base.items())) or "none yet"
    t.caption = f"deliveries per base: {per_base}"
    t.caption_justify = "left"
    return t


def status_table(alive: list[tuple[str, str]], statuses: dict) -> Table:
    """`swarm status`: the live processes from their tokens, with each robot's last status."""
    from swarm.fleet.supervisor import imitation_cell

    t = Table(title="live processes")
    imitating = any(imitation_cell(st.extra) for st in statuses.values())
    cols = ["role", "id", "t", "controller / state", "deliveries", "led", "dropped", "restarts"]
    for col in cols + ([IMITATION] if imitating else []):
        t.add_column(col)
    for role, ident in alive:
        st = statuses.get(ident) if role == "robot" else None
        extra = [imitation_cell(st.extra) or "-" if st else "-"] if imitating else []
        if st is None:
            t.add_row(role, ident, "-", "-", "-", "-", "-", "-", *extra)
        else:
            t.add_row(role, ident, f"{st.t:.1f}", f"{st.controller} / {st.state}",
                      str(st.deliveries), f"{st.led:.4g}", str(st.dropped), str(st.restarts), *extra)
    return t
