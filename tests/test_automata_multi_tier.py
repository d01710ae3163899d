"""tasks/multi_tier.yaml (004 Fig. 5.10) on synthetic signal traces that reproduce Fig.
5.11: contact with layer 1, a false found hole and the fallback into the suspended search,
a true found hole, the next layer (boundary location, search initialisation, rectangular
search), holes aligned from position alone, the bottom, accept. The tool follows the
attractor in x-y exactly; the trace scripts z and the sensed force, and the container's
walls push back when the peg reaches them."""

from pathlib import Path

import numpy as np
import pytest

from chamfer.automata import Executor, compile_task, load_task, validate
from chamfer.signal_stage import SignalStage

TASK = Path(__file__).parent.parent / "tasks" / "multi_tier.yaml"
AXES = ("x", "y", "z", "rz")
WALL = 0.095 - 0.0255  # container half width minus peg radius: where the wall is felt
DT = 1e-3


class Trace:
    def __init__(self, overrides=None):
        self.ex = Executor(compile_task(load_task(TASK, overrides)), AXES)
        self.sb = SignalStage(AXES)
        self.t, self.fz = 0.0, 0.0
        self.pose = np.array([0.0, 0.0, 0.030, 0.0])
        self.ex.start(self.signals(), self.pose)

    def signals(self):
        x, y = self.pose[0], self.pose[1]
        fx = -30.0 if x > WALL else 30.0 if x < -WALL else 0.0
        fy = -30.0 if y > WALL else 30.0 if y < -WALL else 0.0
        return self.sb.update(self.t, self.pose, np.zeros(4), [fx, fy, self.fz, 0, 0, 0])

    def run(self, seconds, fz=None, z=None, until=None):
        if fz is not None:
            self.fz = fz
        if z is not None:
            self.pose[2] = z
        for _ in range(int(round(seconds / DT))):
            self.t = round(self.t + DT, 9)
            b = self.ex.tick(self.signals(), self.pose.copy())
            self.pose[:2] = b.attractor[:2]  # perfect x-y tracking
            if until and self.ex.state == until:
                return b
        assert until is None, f"never reached {until}; in {self.ex.state}"
        return b


def seq(ex, start=0):
    return [(e.name, e.source, e.dest) for e in ex.events[start:]]


S, B = "search.", "search.boundary_location."


def test_multi_tier_is_valid_and_overridable():
    assert validate(TASK) == []
    assert load_task(TASK, {"layers": "4"}).variables["layers"] == 4.0


def test_fig_5_11_false_found_hole_then_true_one_then_next_layers():
    tr = Trace({"layers": "3"})
    ex = tr.ex
    tr.run(2.9)                                            # M1: moving down, no contact
    assert ex.state == "approach" and ex.events == []
    # (1a) t ≈ 3 s: the contact spike -> S1; layer 1 skips boundary location (condition
    # P) and the known hole position makes search initialisation a no-op
    tr.run(0.1, fz=35.0, z=0.0, until=S + "search_initialisation")
    tr.run(0.002, fz=20.0, until=S + "rectangular_search")
    assert seq(ex) == [("contacted_layer", "approach", S + "search_initialisation"),
                       ("done", S + "search_initialisation", S + "rectangular_search")]
    assert ex.events[0].values["fz"] == 35.0 and ex.events[0].values["held"] == pytest.approx(0.010)
    tr.run(0.9)                                            # searching, pressing 20 N
    # (2) t ≈ 4 s: force lost, the peg sinks 1 mm: found hole, z0 = Z, layer++
    b = tr.run(0.1, fz=0.0, z=-0.001, until="move")
    suspended_at = ex._skills[S + "rectangular_search"].attractor()[0][:2].copy()
    suspended_elapsed = ex._skills[S + "rectangular_search"].elapsed
    fh = ex.events[-1]
    assert (fh.name, fh.source, fh.dest) == ("found_hole", S + "rectangular_search", "move")
    assert fh.values["force_dropped.peak"] == 20.0 and fh.values["force_dropped.signal"] == 0.0
    assert fh.assigned == {"z0": -0.001, "layer": 2.0, "tops": (-0.001,)}
    # (3a) immediately the force spikes: contacted layer; (3b) the peg has not gone
    # down a layer (z0 - Z = 0.5 mm < 6 mm): the found hole was false -> layer--, back
    # into S1 where the search was suspended
    b = tr.run(0.1, fz=35.0, z=-0.0015, until=S + "rectangular_search")
    cl = ex.events[-1]
    assert (cl.name, cl.source, cl.dest) == ("contacted_layer", "move", S + "rectangular_search")
    assert cl.assigned == {"layer": 1.0}
    assert ex.variables["layer"] == 1.0 and ex.variables["z0"] == -0.001
    assert np.allclose(b.attractor[:2], suspended_at, atol=1e-12)     # where it stopped
    assert ex._skills[S + "rectangular_search"].elapsed == pytest.approx(suspended_elapsed)
    # (4) the search goes on until t = 25 s ...
    tr.run(25.0 - tr.t, fz=20.0, z=0.0)
    assert ex.state == S + "rectangular_search"
    # (5) force lost again: found hole, z0 = Z, layer = 2
    tr.run(0.1, fz=0.0, z=-0.002, until="move")
    assert ex.variables["layer"] == 2.0 and ex.variables["z0"] == -0.002
    # (6a) the peg drops through and hits layer 2: Z - z0 = 11 mm > 6 mm, the found hole
    # was true (6b) -> a fresh search of layer 2, which begins with boundary location
    tr.run(0.5, z=-0.013)
    assert ex.state == "move"                              # 11 mm down: not yet "aligned"
    tr.run(0.1, fz=35.0, until=B + "to_xmax")
    assert ex.events[-1].name == "contacted_layer" and ex.events[-1].assigned == {}
    n = len(ex.events)
    # boundary location: no downward force; the walls stop each sweep
    tr.run(30.0, fz=0.0, until=S + "search_initialisation")
    assert seq(ex, n) == [("wall_x", B + "to_xmax", B + "to_xmin"), ("wall_x", B + "to_xmin", B + "to_ymax"),
                          ("wall_y", B + "to_ymax", B + "to_ymin"),
                          ("wall_y", B + "to_ymin", S + "search_initialisation")]
    v = ex.variables
    assert v["located"] is True
    for k, sign in (("xmax", 1), ("xmin", -1), ("ymax", 1), ("ymin", -1)):
        assert sign * v[k] == pytest.approx(WALL, abs=0.001), k
    assert v["hole_x"] == pytest.approx(0.0, abs=0.001) and v["hole_y"] == pytest.approx(0.0, abs=0.001)
    # search initialisation leads to the centre (at 10 mm/s), then the rectangular search
    tr.run(15.0, fz=20.0, until=S + "rectangular_search")
    assert np.hypot(*tr.pose[:2]) < 1e-3
    tr.run(3.0)
    tr.run(0.1, fz=0.0, z=-0.012, until="move")            # layer 2's hole: layer = 3
    assert ex.variables["layer"] == 3.0 and ex.variables["tops"] == (-0.001, -0.002, -0.012)
    # layer 3's hole is aligned: the peg sinks past 13 mm without any force (Fig. 5.9)
    tr.run(0.1, z=-0.0255, until="move")
    ha = ex.events[-1]
    assert (ha.name, ha.source, ha.dest) == ("holes_aligned", "move", "move")
    assert ha.assigned == {"z0": pytest.approx(-0.023), "layer": 4.0}
    assert ha.values["signal"] == pytest.approx(0.0135)
    # the bottom of the container: contacted layer with layer > layers -> accept
    tr.run(0.1, fz=35.0, z=-0.034, until="accept")
    assert ex.final and ex.outcome == "accept"
    assert [e.name for e in ex.events] == [
        "contacted_layer", "done", "found_hole", "contacted_layer", "found_hole",
        "contacted_layer", "wall_x", "wall_x", "wall_y", "wall_y", "done", "found_hole",
        "holes_aligned", "contacted_layer"]
    assert ex.visited[:4] == ["approach", "search", S + "search_initialisation", S + "rectangular_search"]
    assert ex.visited.count(S + "boundary_location") == 1 and ex.visited[-1] == "accept"


def test_boundary_location_runs_once():
    """A false found hole on layer 2 falls back into the suspended rectangular search:
    boundary location is not repeated (condition P, and deep history)."""
    tr = Trace()
    ex = tr.ex
    ex.env.update(layer=2.0)
    tr.run(0.1, fz=35.0, z=0.0, until=B + "to_xmax")
    tr.run(30.0, fz=0.0, until=S + "search_initialisation")
    tr.run(15.0, fz=20.0, until=S + "rectangular_search")
    tr.run(1.0)
    tr.run(0.1, fz=0.0, z=-0.001, until="move")
    tr.run(0.1, fz=35.0, until=S + "rectangular_search")
    assert ex.visited.count(B + "to_xmax") == 1 and ex.variables["layer"] == 2.0


def test_no_hole_found_faults():
    tr = Trace()
    tr.run(0.1, fz=35.0, z=0.0, until=S + "search_initialisation")
    tr.run(400.0, fz=20.0, until="fault")
    assert tr.ex.events[-1].name in ("done", "too_long")
