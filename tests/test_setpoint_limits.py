"""Setpoints no robot can meet, refused where they are written: a torque above the
robot's wrist (when the file loads), and spring-dampers that make NAC's simulated model
grow each tick (004 eq. 4.3 integrated at the tick: at `chamfer run` and `validate
--robot`, from the robot's model at the start pose). A run that does get a non-finite
command still ends as a fault, with no NaN written to a motor."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

from chamfer.automata import TaskError
from chamfer.cli import main
from chamfer.robots import ROBOTS
from chamfer.scene_check import load
from test_hostile_inputs import BASE

LOCATED = re.compile(r"^.+?:\d+:\d+: \S")
PEG = "tasks/peg_in_hole.yaml"


def _write(tmp_path, text, name="t.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _edit(old, new, text):
    assert old in text, old
    return text.replace(old, new, 1)


def _peg(old, new):
    with open(PEG) as f:
        return _edit(old, new, f.read())


# ------------------------------------------------------------------ torque setpoints
@pytest.mark.parametrize("old, new", [
    ("force: {z: -10 N}", "force: {z: -10 N, rz: 4.5 N*m}"),              # a state's setpoint
    ("force: {z: -10 N}", "force: {z: -10 N, rz: -500 N*m}"),
    ("params: {axis: z, force: -20 N}", "params: {axis: rz, force: -20 N*m}"),  # press about rz
])
def test_a_torque_setpoint_above_the_wrist_is_refused_where_it_is_written(old, new, tmp_path, capsys):
    p = _write(tmp_path, _peg(old, new))
    with pytest.raises(TaskError) as e:
        load(p)
    msg = str(e.value)
    assert LOCATED.match(msg) and "above the 4.394 N·m the adeptone's wrist can exert" in msg, msg
    line = int(msg.split(":")[1])
    assert new.split(":")[-1].strip(" }").split()[0] in open(p).read().splitlines()[line - 1]
    assert main(["validate", p]) == 2


def test_a_torque_within_the_wrist_loads():
    load_text = _peg("force: {z: -10 N}", "force: {z: -10 N, rz: 4.3 N*m}")
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        task = load(_write(Path(d), load_text))
    assert task.states["search"].behaviour.force["rz"] == pytest.approx(4.3)


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_the_declared_wrist_torque_is_the_built_robots_wrist_effort_limit(robot):
    """robots.py declares it without building the robot; the robot as built agrees, and
    at the start pose (less friction and gravity) it can exert no more than that."""
    from chamfer.feasibility import measure

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        at = measure(load(PEG), robot)
    spec = ROBOTS[robot]
    assert at.effort[at.wrist()] == pytest.approx(spec.max_torque)
    for sign in (1, -1):
        assert at.max_force("rz", sign).value <= spec.max_torque


# ------------------------------------------------------------- NAC's model stability
@pytest.fixture(scope="module")
def adeptone():
    from chamfer.feasibility import measure

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return measure(load(PEG), "adeptone")


def _simulate(at, k, d, ticks=3000):
    """NAC's model as controllers/nac.py steps it, about the start pose, from a 1 mm
    offset on every axis: the largest offset at the end."""
    A, dt = at.mobility, at.dt
    x, v = np.full(len(k), 1e-3), np.zeros(len(k))
    with np.errstate(all="ignore"):
        for _ in range(ticks):
            v = v + dt * A @ (-np.asarray(k) * x - np.asarray(d) * v)
            x = x + dt * v
    return float(np.max(np.abs(x)))


@pytest.mark.parametrize("axis", range(4))
def test_the_stable_bound_is_where_the_model_starts_to_grow(adeptone, axis):
    from chamfer.feasibility import model_growth, stable_bound

    k, d = [2000.0, 2000.0, 2000.0, 20.0], [300.0, 300.0, 600.0, 2.0]
    assert model_growth(adeptone, k, d) < 1.0
    assert _simulate(adeptone, k, d) < 1e-3                    # the shipped gains settle
    big = list(d)
    big[axis] = 1e9
    bound = stable_bound(adeptone, k, big, axis, "damping")
    assert 0 < bound < 1e9
    below, above = list(d), list(d)
    below[axis], above[axis] = 0.95 * bound, 1.05 * bound
    assert model_growth(adeptone, k, below) < 1.0 <= model_growth(adeptone, k, above)
    assert _simulate(adeptone, k, below) < 1e-3
    assert not _simulate(adeptone, k, above) < 1.0              # grown past a metre, or NaN
    # the scalar bound of one axis, 2 m / dt, where the axis is one joint's alone (z: the quill)
    if axis == 2:
        assert bound == pytest.approx(2 / (adeptone.mobility[2, 2] * adeptone.dt) - k[2] * adeptone.dt / 2,
                                      rel=1e-6)


def test_the_stable_bound_on_stiffness(adeptone):
    from chamfer.feasibility import model_growth, stable_bound

    k, d = [2000.0, 2000.0, 1e12, 20.0], [300.0, 300.0, 600.0, 2.0]
    bound = stable_bound(adeptone, k, d, 2, "stiffness")
    k[2] = 0.95 * bound
    assert model_growth(adeptone, k, d) < 1.0
    k[2] = 1.05 * bound
    assert model_growth(adeptone, k, d) >= 1.0


@pytest.mark.parametrize("old, new, where", [
    ("z: 1500 N*s/m", "z: 50000 N*s/m", "state 'approach': z damping 50000 N·s/m"),
    ("x: 300 N*s/m", "x: 1e5 N*s/m", "the controller: x damping 100000 N·s/m"),
    ("rz: 2 N*m*s/rad", "rz: 60 N*m*s/rad", "the controller: rz damping 60 N·m·s/rad"),
    ("z: 2000 N/m", "z: 1e9 N/m", "the controller: z stiffness 1e+09 N/m"),
])
def test_gains_that_make_the_model_grow_are_refused_where_written(old, new, where, tmp_path, capsys):
    p = _write(tmp_path, _peg(old, new))
    for argv in (["validate", p, "--robot", "adeptone"], ["run", p]):
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and LOCATED.match(lines[0]), lines
        assert where in lines[0] and "must stay below" in lines[0], lines[0]
        line = int(lines[0].split(":")[1])
        assert new.split(":")[-1].split()[0] in open(p).read().splitlines()[line - 1]


def test_the_shipped_tasks_are_within_the_bound(capsys):
    import glob

    for path in sorted(glob.glob("tasks/*.yaml")):
        assert main(["validate", path, "--robot", "adeptone"]) == 0, capsys.readouterr().err


def test_a_robot_that_runs_its_own_law_for_nac_is_not_held_to_nacs_bound(capsys):
    """The Kinova runs a task's NAC as its current impedance: its light wrist would make
    a 1 kHz NAC model of it unstable at rz 2 N·m·s/rad, but that model is never run."""
    assert ROBOTS["kinova"].name == "kinova"
    assert main(["validate", PEG, "--robot", "kinova"]) == 0, capsys.readouterr().err


def test_a_fault_held_until_max_time_is_still_a_fault_and_no_nan_reaches_a_motor(tmp_path):
    """Gains past the bound, run without the CLI's check: the model grows to NaN, the guard
    faults on the first non-finite command and the motors never see one; the run that
    reaches its max_time while holding reports the fault, not a timeout."""
    from chamfer.run import Run

    text = _edit("x: 300 N*s/m", "x: 1e5 N*s/m", BASE).replace("max_time: 20 s", "max_time: 0.5 s")
    run = Run(load(_write(tmp_path, text)), seed=16)
    written = []
    write = run.robot.write

    def checked(tau):
        written.append(np.all(np.isfinite(tau)))
        write(tau)
    run.robot.write = checked
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = run.execute()
    assert all(written) and len(written) > 100
    assert result.outcome == "fault", (result.outcome, result.fault)
    assert result.fault.startswith("non-finite torque command")
    assert math.isfinite(result.sim_time)
