"""Scenario fault injection: what the sensor reports, when, and what the program makes of it."""

import math
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata import load_task
from chamfer.automata.schema import Injection
from chamfer.faults import Injector
from chamfer.run import Run
from chamfer.telemetry import Telemetry

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


def test_injector_sets_and_adds_within_its_window_only():
    inj = Injector([Injection(1.0, 0.05, "fz", value=0.0), Injection(2.0, 0.0, "tx", add=3.0)], dt=1e-3)
    for t, fz, tx in ((0.999, 10.0, 1.0), (1.0, 0.0, 1.0), (1.049, 0.0, 1.0), (1.05, 10.0, 1.0),
                      (2.0, 10.0, 4.0), (2.001, 10.0, 1.0)):
        w = np.array([0.0, 0.0, 10.0, 1.0, 0.0, 0.0])
        inj(t, w)
        assert (w[2], w[3]) == (fz, tx), t


def test_a_dead_force_channel_faults_the_run():
    r = Run(load_task(TASK), seed=1, max_time=3.0,
            inject=[Injection(1.0, 0.1, "fz", value=math.nan)]).execute()
    assert r.outcome == "fault" and "non-finite" in r.fault
    assert r.events[-1]["t"] == pytest.approx(1.0, abs=2e-3)


def test_a_dropout_during_the_search_is_a_false_found_hole_that_is_recovered():
    task = load_task(TASK)
    scenario = next(s for s in task.scenarios if s.name == "false found hole")
    # to just past the recovery; the scenario seed (tasks/peg_in_hole.yaml) runs it to its accept
    r = Run(task, seed=1, inject=scenario.inject, max_time=5.5).execute()
    names = [e["name"] for e in r.events]
    first_drop = names.index("force_dropped")
    assert r.events[first_drop]["t"] == pytest.approx(5.03, abs=0.01)  # 30 ms into the dropout
    assert names[first_drop + 1] == "contact" and r.events[first_drop + 1]["to"] == "search"


class SensedFz(Telemetry):
    def __init__(self):
        self.fz = []

    def tick(self, t, signals, behaviour, state):
        self.fz.append(signals["fz"])


def test_a_faked_spike_moves_the_signals_but_not_the_reported_peak_contact_force():
    spike = [Injection(0.1, 0.03, "fz", value=60.0)]      # in free air, before any contact
    seen = SensedFz()
    r = Run(load_task(TASK), seed=1, max_time=0.3, inject=spike, telemetry=seen).execute()
    assert max(seen.fz) > 40.0                   # the program saw the spike ...
    assert r.peak_force < 5.0                    # ... the peg touched nothing
