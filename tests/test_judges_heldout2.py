"""Cheap tests for the second round of held-out one-line bugs the targeted tests let
through (docs/testing.md, "Held-out bugs, second round"): each fails on its bug and
passes on the code. Unit tests, no physics (milliseconds each)."""

import math

import numpy as np
import pytest

from chamfer.automata.errors import ExpressionError
from chamfer.automata.expressions import compile_expr
from chamfer.automata.units import parse_value
from chamfer.safety import SafetySupervisor
from chamfer.skills import REGISTRY
from chamfer.statistical import _upper_tail, lower_bound, min_trials
from chamfer.sweep import summarise

from test_automata_executor import _minimal, _signals

ORIGIN = np.array([0.1, -0.2, 0.3, 0.4])


# -- lissajous: done after ``cycles`` periods of the slower axis ----------------------
def test_a_lissajous_is_done_after_its_cycles_of_the_slower_axis():
    sk = REGISTRY["lissajous"](amplitude_x=0.01, amplitude_y=0.008, freq_x=0.1, freq_y=0.11, cycles=1.0)
    sk.start(ORIGIN, 0.0)
    sk.update(9.5)        # 1/0.11 = 9.09 s: the faster axis' period is over, not the slower's
    assert not sk.done
    sk.update(10.001)     # 1/0.1 s
    assert sk.done


# -- lissajous: a negative phase leads the attractor down to the figure's start -------
def test_a_lissajous_with_a_negative_phase_is_led_down_to_where_its_figure_starts():
    p = dict(amplitude_x=0.01, amplitude_y=0.008, freq_x=0.3, freq_y=0.33, phase=-math.pi / 2)
    sk = REGISTRY["lissajous"](**p)
    sk.start(ORIGIN, 0.0)
    lead = sk.lead
    pose, vel = sk.update(lead * (1 - 1e-6))
    assert vel[1] < 0
    assert pose[1] - ORIGIN[1] == pytest.approx(-0.008, abs=1e-8)   # B sin(-90 deg)
    after, _ = sk.update(lead + 1e-3)
    assert abs(after[1] - pose[1]) < 1e-4                            # no jump onto the figure


# -- a skill started afresh is not done, whatever its last run ended as ---------------
def test_a_skill_started_again_after_it_was_done_is_not_done():
    sk = REGISTRY["raster"](width=0.002, height=0.002, step=0.002, speed=0.1)
    sk.start(ORIGIN, 0.0)
    sk.update(1.0)
    assert sk.done
    sk.start(ORIGIN, 2.0)
    assert not sk.done
    sk.update(2.001)
    assert not sk.done


# -- the executor: re-entering an active ancestor exits and enters below it only, leaf first
NESTED = ("  wait:\n    transitions:\n      - {on: contact, to: accept}\n",
          "  outer:\n    entry: [z0 = z0 + 1 mm]\n    initial: mid\n    states:\n"
          "      mid:\n        exit: [z0 = z0 + 5 mm]\n        initial: leaf\n        states:\n"
          "          leaf:\n            exit: [depth = z0]\n"
          "            transitions:\n              - {on: contact, to: mid}\n")


def test_a_transition_to_an_active_ancestor_re_enters_it_and_leaves_its_parent_alone():
    ex = _minimal(NESTED, ("initial: wait", "initial: outer"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    assert ex.state == "outer.mid.leaf" and ex.variables["z0"] == pytest.approx(0.001)
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "outer.mid.leaf"
    # leaf's exit (depth = 1 mm), then mid's (z0 = 6 mm); outer neither left nor entered
    assert ex.variables == pytest.approx({"z0": 0.006, "depth": 0.001})


# -- the restricted evaluator: a comparison chain holds only when every link does ------
NAMES = {"z": "length", "layer": "number"}


@pytest.mark.parametrize("text, value", [("1 mm < z < 5 mm", False), ("20 mm < z < 30 mm", False),
                                         ("1 mm < z < 30 mm", True)])
def test_a_comparison_chain_needs_every_link(text, value):
    assert compile_expr(text, NAMES).fn({"z": 0.010}) is value


def test_a_constant_exponent_beyond_the_limit_is_refused_at_load_either_sign():
    for text in ("layer ** 65", "layer ** -65"):
        with pytest.raises(ExpressionError, match="exponent above"):
            compile_expr(text, NAMES)


# -- units: every single unit of the table against its SI value written out -----------
@pytest.mark.parametrize("text, kind, si", [
    ("1 m", "length", 1.0), ("1 cm", "length", 1e-2), ("1 mm", "length", 1e-3), ("1 um", "length", 1e-6),
    ("1 rad", "angle", 1.0), ("180 deg", "angle", math.pi),
    ("1 s", "time", 1.0), ("1 ms", "time", 1e-3), ("1 us", "time", 1e-6), ("1 min", "time", 60.0),
    ("1 N", "force", 1.0), ("1 kN", "force", 1e3), ("1 N*m", "torque", 1.0), ("1 N*mm", "torque", 1e-3),
    ("1 kg", "mass", 1.0), ("1 g", "mass", 1e-3),
    ("1 kg/m^3", "density", 1.0), ("1 g/cm^3", "density", 1e3),
    ("1 Hz", "frequency", 1.0), ("1 kHz", "frequency", 1e3),
])
def test_each_single_unit_reads_its_si_value(text, kind, si):
    assert parse_value(text, kind) == pytest.approx(si, rel=1e-12)


# -- statistical scenarios: the all-succeeded bound and the trials it needs -----------
@pytest.mark.parametrize("n", [1, 10, 59])
def test_the_bound_when_every_trial_succeeds_leaves_one_minus_confidence_above_it(n):
    p = lower_bound(n, n, 0.95)
    assert _upper_tail(n, n, p) == pytest.approx(0.05)      # P(n of n | p) = p^n = alpha


def test_at_least_95_percent_with_95_percent_confidence_takes_59_trials():
    assert min_trials(0.95, 0.95) == 59                     # 0.95^59 = 0.048, 0.95^58 = 0.051
    assert lower_bound(59, 59, 0.95) >= 0.95 > lower_bound(58, 58, 0.95)


# -- the sweep summary: each controller's failures and audit are its own --------------
def test_a_sweep_summary_counts_each_controllers_failures_and_audit_apart():
    def trial(c, outcome, assembled, state="search"):
        return {"controller": c, "outcome": outcome, "sim_time": 5.0, "peak_force": 10.0, "fault": "",
                "last_event": "done", "last_state": state, "assembled": assembled}
    nac, imp = summarise([trial("nac", "accept", True), trial("nac", "fault", False, "probe"),
                          trial("implicit", "accept", False), trial("implicit", "fault", True)])
    assert nac["common_failure"] == "done in probe (1)" and imp["common_failure"] == "done in search (1)"
    assert (nac["false_accepts"], nac["hidden_successes"]) == (0, 0)
    assert (imp["false_accepts"], imp["hidden_successes"]) == (1, 1)


# -- safety: a non-finite tool pose on any axis faults on that tick --------------------
@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_a_non_finite_tool_position_on_any_axis_faults(axis):
    signals = {"f_norm": 0.0, "x": 0.0, "y": 0.0, "z": 0.0, axis: math.nan}
    q = np.zeros(2)
    assert SafetySupervisor().check(signals, q, q) == "non-finite tool pose"
