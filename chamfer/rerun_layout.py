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


def task_eye(target, extent: float = 0.12) -> rrb.EyeControls3D:
    """The 3D view's camera on the task: orbiting ``target`` (the task frame's origin,
    world) from the front, above and to the side, far enough that a region ``extent``
    metres across (part, fixture, attractor) fills the view, not the whole robot."""
    import numpy as np

    target = np.asarray(target, float)
    direction = np.array([0.55, -0.75, 0.45])
    eye = target + 4.5 * max(extent, 0.04) * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0.0, 0.0, 1.0])


def blueprint(axes, depth: int = 1, eye: rrb.EyeControls3D | None = None) -> rrb.Blueprint:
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
        rrb.Horizontal(rrb.Spatial3DView(name="scene", origin="world", eye_controls=eye), right,
                       column_shares=[1, 1]),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )


__all__ = ["EVENTS", "STATE", "WRENCH", "blueprint", "series_path", "task_eye"]
