"""The human-readable run summary: an event's own values in the units of what they measure."""

from types import SimpleNamespace

from chamfer.automata.loader import load_task
from chamfer.automata.signals import signal_kinds
from chamfer.summary import detector_kinds, format_summary

from test_automata_loader import REFERENCE


def test_an_events_signal_threshold_and_hold_carry_their_units(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text(REFERENCE.replace(
        "  too_long:", "  stuck: {stall: abs(vz), below: 0.5 mm/s, force: fz, above: 15 N, hold: 300 ms}\n"
        "  slow_turn: {stall: abs(wz), below: 2 deg/s, force: abs(tz), above: 1 N*m}\n  too_long:", 1))
    task = load_task(path)
    events = [{"t": 1.0, "name": "inserted", "from": "insert", "to": "accept",
               "values": {"z": -0.00903, "signal": -0.00903, "threshold": -0.009, "held": 0.0}},
              {"t": 2.0, "name": "contact", "from": "approach", "to": "search",
               "values": {"fz": 9.5, "signal": 9.5, "threshold": 8.0, "held": 0.02}},
              {"t": 3.0, "name": "stuck", "from": "insert", "to": "fault", "values": {"speed": 0.0002, "force": 16.0}},
              {"t": 4.0, "name": "slow_turn", "from": "insert", "to": "fault", "values": {"speed": 0.01745, "force": 1.5}}]
    r = SimpleNamespace(task="t", seed=1, controller="nac", outcome="accept", sim_time=1.0, wall_time=1.0,
                        real_time_factor=1.0, ticks=1000, visited=["approach", "accept"], events=events,
                        peak_force=9.5, saturation={}, fault=None, timing_us={})
    text = format_summary(r, signal_kinds(task.axes) | task.variable_kinds, detectors=detector_kinds(task))
    assert "z=-9.03 mm  signal=-9.03 mm  threshold=-9 mm  held=0 s" in text
    assert "fz=9.5 N  signal=9.5 N  threshold=8 N  held=0.02 s" in text
    assert "speed=0.2 mm/s  force=16 N" in text
    assert "speed=0.9998 deg/s  force=1.5 N·m" in text
