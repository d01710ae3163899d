"""Entity names and the default Rerun blueprint of a run.

Layout: the 3D scene on the left; on the right, a panel like 004 Fig. 5.11 (z force and
z position over time, with a marker at every event), the state timeline and the event
log; all other series (every force, torque, position and attractor axis) in tabs below.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from chamfer.automata.signals import WRENCH, attractor_name

EVENTS = "events"            # TextLog: one entry per event
STATE = "automaton/state"    # StateChange: the active state path, one lane per nesting level


def series_path(group: str, name: str) -> str:
    """``signals/force/fz``, ``signals/position/z``, ``signals/events/fz`` (markers), ..."""
    return f"signals/{group}/{name}"


def blueprint(axes, depth: int = 1) -> rrb.Blueprint:
    z_att = attractor_name("z")
    fig = rrb.Vertical(
        rrb.TimeSeriesView(name="z force (N)",
                           contents=[series_path("force", "fz"), series_path("events", "fz")]),
        rrb.TimeSeriesView(name="z position (m), attractor",
                           contents=[series_path("position", "z"), series_path("attractor", z_att),
                                     series_path("events", "z")]),
        name="Fig. 5.11: z force and z position",
    )
    tabs = rrb.Tabs(
        rrb.TimeSeriesView(name="force (N)", origin="signals/force"),
        rrb.TimeSeriesView(name="torque (N·m)", origin="signals/torque"),
        rrb.TimeSeriesView(name="position (m, rad)", origin="signals/position"),
        rrb.TimeSeriesView(name="attractor (m, rad)", origin="signals/attractor"),
        rrb.TextDocumentView(name="task", origin="task"),
    )
    right = rrb.Vertical(
        fig,
        rrb.StateTimelineView(name="state", origin=STATE),
        rrb.TextLogView(name="events", origin=EVENTS),
        tabs,
        row_shares=[4, 1 + depth, 2, 3],
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(name="scene", origin="world"), right, column_shares=[1, 1]),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )


__all__ = ["EVENTS", "STATE", "WRENCH", "blueprint", "series_path"]
