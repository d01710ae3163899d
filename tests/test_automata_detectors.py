import pytest

from chamfer.automata.detectors import REGISTRY, Threshold, Timeout
from chamfer.automata.expressions import compile_expr

NAMES = {"t": "time", "fz": "force", "depth": "length", "z": "length", "z0": "length"}


def threshold(signal="fz", thr="8 N", above=True, hold=0.0, hyst=0.0):
    return Threshold("d", {"signal": compile_expr(signal, NAMES), "threshold": compile_expr(thr, NAMES),
                           "above": above, "hold": hold, "hysteresis": hyst})


def feed(d, values, dt=1e-3, t0=0.0, **env):
    out = []
    for i, v in enumerate(values):
        out.append(d.update({"t": t0 + i * dt, "fz": v, **env}))
    return out


def test_registry_one_line_per_kind():
    assert REGISTRY == {"threshold": Threshold, "timeout": Timeout}


def test_hold_fires_once_then_rearms():
    d = threshold(hold=0.003)
    d.reset(0.0)
    fired = feed(d, [9, 9, 9, 9, 9, 9, 0, 9, 9, 9, 9])
    assert fired == [False, False, False, True, False, False, False, False, False, False, True]
    assert d.values["fz"] == 9 and d.values["threshold"] == 8 and d.values["held"] == pytest.approx(0.003)


def test_below_and_variable_threshold():
    d = threshold("z0 - z", "depth")
    d.reset(0.0)
    assert not d.update({"t": 0.0, "z0": 0.01, "z": 0.005, "depth": 0.009})
    assert d.update({"t": 0.001, "z0": 0.01, "z": 0.0, "depth": 0.009})
    b = threshold(above=False, thr="2 N")
    b.reset(0.0)
    assert feed(b, [3, 1]) == [False, True]


def test_hysteresis_keeps_condition_on():
    d = threshold(hold=0.003, hyst=2.0)
    d.reset(0.0)
    # dips to 7 N (above 8 - 2) do not restart the hold timer; a dip to 5 N does
    assert feed(d, [9, 7, 7, 9]) == [False, False, False, True]
    d.reset(0.0)
    assert feed(d, [9, 5, 9, 9, 9]) == [False, False, False, False, False]
    # and without hysteresis the dip to 7 N restarts it
    e = threshold(hold=0.003)
    e.reset(0.0)
    assert feed(e, [9, 7, 7, 9]) == [False, False, False, False]


def test_reset_clears_hold_timer():
    d = threshold(hold=0.003)
    d.reset(0.0)
    feed(d, [9, 9, 9])
    d.reset(0.003)
    assert feed(d, [9, 9, 9], t0=0.003) == [False, False, False]


def test_timeout_counts_from_reset():
    d = Timeout("too_long", {"after": 1.0})
    d.reset(5.0)
    assert not d.update({"t": 5.9})
    assert d.update({"t": 6.0})
    assert not d.update({"t": 7.0})    # once
    d.reset(7.0)
    assert not d.update({"t": 7.5}) and d.update({"t": 8.0})
