"""Every detector kind on hand-made signal sequences, built through the loader (so the
task-file form and its units are what is tested)."""

import math
import re
from pathlib import Path

import pytest

from chamfer.automata.compiler import compile_task
from chamfer.automata.detector_base import Held
from chamfer.automata.detectors import REGISTRY
from chamfer.automata.errors import TaskError
from chamfer.automata.loader import load_task_text
from chamfer.params import Param

DATA = Path(__file__).parent / "data"
MINIMAL = (DATA / "minimal.yaml").read_text()


def make(spec: str, extra: str = ""):
    """The detector ``d`` with task-file form ``spec`` (plus ``extra`` detector lines)."""
    text = MINIMAL.replace("detectors:\n", f"detectors:\n  d: {spec}\n{extra}")
    return compile_task(load_task_text(text, "t.yaml")).make_detector("d")


def env(t, **kw):
    base = {"t": t, "fz": 0.0, "fx": 0.0, "z": 0.0, "z0": 0.0, "depth": 0.009, "vx": 0.0,
            "vy": 0.0, "vz": 0.0, "f_norm": 0.0, "tx": 0.0, "ty": 0.0, "tz": 0.0}
    base.update(kw)
    return base


def feed(d, key, values, dt=1e-3, t0=0.0, **kw):
    d.reset(env(t0, **{key: values[0]}, **kw))
    return [d.update(env(t0 + i * dt, **{key: v}, **kw)) for i, v in enumerate(values)]


def test_registry_one_line_per_kind():
    assert set(REGISTRY) == {"threshold", "edge", "change", "stall", "timeout", "all", "any"}
    assert all(REGISTRY[k].kind == k for k in REGISTRY)


def test_hold_fires_once_then_rearms():
    d = make("{signal: fz, above: 8 N, hold: 3 ms}")
    fired = feed(d, "fz", [9, 9, 9, 9, 9, 9, 0, 9, 9, 9, 9])
    assert fired == [False, False, False, True, False, False, False, False, False, False, True]
    assert d.values["fz"] == 9 and d.values["threshold"] == 8 and d.values["held"] == pytest.approx(0.003)


def test_below_and_variable_threshold():
    d = make("{signal: z0 - z, above: depth}")
    d.reset(env(0.0))
    assert not d.update(env(0.0, z0=0.01, z=0.005))
    assert d.update(env(0.001, z0=0.01, z=0.0))
    assert feed(make("{signal: fz, below: 2 N}"), "fz", [3, 1]) == [False, True]


def test_hysteresis_keeps_condition_on():
    d = make("{signal: fz, above: 8 N, hold: 3 ms, hysteresis: 2 N}")
    # dips to 7 N (above 8 - 2) do not restart the hold timer; a dip to 5 N does
    assert feed(d, "fz", [9, 7, 7, 9]) == [False, False, False, True]
    assert feed(d, "fz", [9, 5, 9, 9, 9]) == [False, False, False, False, False]
    e = make("{signal: fz, above: 8 N, hold: 3 ms}")
    assert feed(e, "fz", [9, 7, 7, 9]) == [False, False, False, False]


def test_lowpass_delays_a_step_and_ignores_a_spike():
    raw = make("{signal: fz, above: 8 N}")
    lp = make("{signal: fz, above: 8 N, lowpass: 10 Hz}")
    spike = [0, 50, 0, 0, 0]
    assert any(feed(raw, "fz", spike)) and not any(feed(lp, "fz", spike))
    step = feed(lp, "fz", [0] + [20] * 100)
    # first order, 10 Hz: 1 - exp(-2π·10·t) > 0.4 after t ≈ 8.1 ms
    assert step.index(True) == 9


def test_torque_threshold_is_checked_in_N_m():
    d = make("{signal: 'norm(tx, ty)', above: 2 N*m}")
    d.reset(env(0))
    assert not d.update(env(0.001, tx=1.0, ty=1.0)) and d.update(env(0.002, tx=2.0, ty=1.0))
    with pytest.raises(TaskError, match="expects torque, got force"):
        make("{signal: tz, above: 2 N}")


def test_edge_falls_only_after_it_was_high():
    d = make("{edge: fz, falls_from: 8 N, to: 2 N}")
    assert feed(d, "fz", [0, 1, 0, 1]) == [False] * 4          # never high: no drop
    assert feed(d, "fz", [0, 9, 12, 5, 1]) == [False, False, False, False, True]
    assert d.values["peak"] == 12 and d.values["signal"] == 1
    rise = make("{edge: fz, rises_from: 2 N, to: 20 N}")
    assert feed(rise, "fz", [10, 1, 30], ) == [False, False, True]


def test_change_from_variable_and_from_entry():
    d = make("{change: z, from: z0, by: -11 mm}")
    d.reset(env(0, z=0.0, z0=0.02))
    assert not d.update(env(0.001, z=0.01, z0=0.02))       # moved -10 mm
    assert d.update(env(0.002, z=0.008, z0=0.02))           # -12 mm
    assert d.values["change"] == pytest.approx(-0.012)
    e = make("{change: z, from: entry, beyond: 5 mm}")
    assert feed(e, "z", [0.1, 0.104, 0.094]) == [False, False, True]


def test_stall_needs_slow_and_pushing_for_the_hold():
    d = make("{stall: 'norm(vx, vy, vz)', below: 1 mm/s, force: f_norm, above: 20 N, hold: 2 ms}")
    d.reset(env(0))
    seq = [(0.01, 30), (0.0, 30), (0.0, 30), (0.0, 10), (0.0, 30), (0.0, 30), (0.0, 30)]
    out = [d.update(env(i * 1e-3, vx=v, f_norm=f)) for i, (v, f) in enumerate(seq)]
    assert out == [False, False, False, False, False, False, True]
    with pytest.raises(TaskError, match="stall needs a speed"):
        make("{stall: z, below: 1 mm, force: f_norm, above: 20 N}")


def test_timeout_counts_from_reset():
    d = make("{after: 1 s}")
    d.reset(env(5.0))
    assert not d.update(env(5.9))
    assert d.update(env(6.0))
    assert not d.update(env(7.0))    # once
    d.reset(env(7.0))
    assert not d.update(env(7.5)) and d.update(env(8.0))


def test_all_and_any_combine_levels():
    extra = "  hi: {signal: fz, above: 8 N}\n  deep: {signal: z0 - z, above: depth}\n"
    both = make("{all: [hi, deep]}", extra)
    both.reset(env(0))
    assert not both.update(env(0, fz=9))
    assert both.update(env(0.001, fz=9, z0=0.01, z=0.0))
    assert not both.update(env(0.002, fz=9, z0=0.01, z=0.0))  # once while it holds
    assert set(both.values) >= {"hi.fz", "deep.signal"}
    either = make("{any: [hi, deep]}", extra)
    either.reset(env(0))
    assert either.update(env(0, fz=9))


EDGE_AND_DEPTH = "  drop: {edge: fz, falls_from: 15 N, to: 3 N}\n  deep: {signal: z0 - z, above: depth}\n"


def test_an_edge_is_on_only_on_the_tick_it_fires():
    """004 §5.5.2's found hole is the force's fall, a moment: the edge's level is on the
    tick it fires and off after it, while the force stays low or comes back between
    ``to`` and ``falls_from``; on again only at the next edge."""
    d = make("{edge: fz, falls_from: 15 N, to: 3 N}")
    d.reset(env(0, fz=0))
    levels = []
    for i, f in enumerate([20, 1, 1, 8, 1, 20, 1]):
        d.update(env(i * 1e-3, fz=f))
        levels.append(d.on)
    assert levels == [False, True, False, False, False, False, True]


def test_any_of_an_edge_fires_again_on_its_other_detector_after_the_edges_tick():
    """``any: [drop, deep]`` fires on the drop; the force then back at 8 N (between 3 N
    and 15 N) leaves the edge off, so the peg sinking past ``depth`` later is a second
    event (before, the edge's level stayed on and hid it)."""
    either = make("{any: [drop, deep]}", EDGE_AND_DEPTH)
    either.reset(env(0, fz=0))
    fired = [either.update(env(i * 1e-3, fz=f, z0=0.01, z=z))
             for i, (f, z) in enumerate([(20, 0.01), (1, 0.01), (8, 0.01), (8, 0.01), (8, 0.0)])]
    assert fired == [False, True, False, False, True]


def test_all_of_an_edge_is_the_edge_while_the_other_holds():
    """``all: [drop, deep]``: the drop while the peg is deep fires; the peg sinking past
    ``depth`` after the drop, the force still low, is not the drop."""
    both = make("{all: [drop, deep]}", EDGE_AND_DEPTH)
    both.reset(env(0, fz=0))
    seq = [(20, 0.0), (1, 0.0), (1, 0.0)]  # deep already: the drop fires it, once
    assert [both.update(env(i * 1e-3, fz=f, z0=0.01, z=z)) for i, (f, z) in enumerate(seq)] == [False, True, False]
    both.reset(env(0, fz=0))
    seq = [(20, 0.01), (1, 0.01), (1, 0.0), (1, 0.0)]  # deep only after the drop: no event
    assert not any(both.update(env(i * 1e-3, fz=f, z0=0.01, z=z)) for i, (f, z) in enumerate(seq))


@pytest.mark.parametrize("spec,match", [
    ("{all: [d]}", "needs two or more"),
    ("{all: [contact, nope]}", "unknown detector 'nope'"),
    ("{edge: fz, falls_from: 2 N, to: 8 N}", "'to' must be below"),
    ("{change: z, by: 1 mm}", "^t.yaml:9:6: detector 'd' needs 'from'$"),
    ("{stall: 1 mm/s, below: 1 mm/s, force: 'fz > 1 N', above: 1 N}",
     "^t.yaml:9:44: detector 'd' force must be a quantity, got a boolean$"),
    ("{signal: fz, above: 8 N, lowpass: 5 ms}", "expects Hz"),
    ("{signal: fz > 1 N, above: 1}", "must be a quantity"),
    ("{edge: \"'fz'\", falls_from: 8 N, to: 2 N}", "detector 'd' edge must be a quantity, got a string"),
    ("{edge: fz, falls_from: 8 N}", "^t.yaml:9:6: detector 'd' needs 'to'$"),
])
def test_detector_errors(spec, match):
    with pytest.raises(TaskError, match=match):
        make(spec)


class _Band(Held):
    """A declared kind (docs/extending.md's form): the signal within ``within`` of ``at``
    for ``hold``, its keys parsed by the inherited ``parse`` from ``params``."""
    kind = marker = "band"
    params = {"at": Param("force", None, "the value it settles at"),
              "within": Param("force", 1.0, "half-width of the band", positive=True),
              "hold": Param("time", 0.0, "how long it stays in the band", nonnegative=True),
              "lowpass": Param("frequency", 1e6, "the signal's low-pass cutoff", positive=True)}

    def update(self, env):
        s = self.signal(env)
        return self._step(env, abs(s - self.arg("at", env)) <= self.arg("within", env), {"signal": s})


@pytest.fixture
def band(monkeypatch):
    monkeypatch.setitem(REGISTRY, "band", _Band)


def test_a_declared_kind_takes_its_keys_from_params(band):
    assert _Band.keys == ("band", "at", "within", "hold", "lowpass")
    d = make("{band: fz, at: 'fx + 10 N', within: 2 N, hold: 2 ms}")
    # at is an expression read every tick; within and hold in SI; lowpass its default
    assert feed(d, "fz", [0, 11, 11, 11, 11], fx=0.5) == [False, False, False, True, False]
    # the event's values name every signal its expressions read, the marker's and the keys'
    assert d.values["fz"] == 11 and d.values["fx"] == 0.5 and d.values["held"] == pytest.approx(0.002)
    with pytest.raises(TaskError, match="needs 'at'"):
        make("{band: fz}")
    # each declared key is checked where it is written, named by its detector and key
    with pytest.raises(TaskError, match=r"^t.yaml:9:34: detector 'd' within expects N or N\*m, got mm$"):
        make("{band: fz, at: 2 N, within: 2 mm}")
    with pytest.raises(TaskError, match=r"^t.yaml:9:34: detector 'd' within must be positive, got '-2 N'$"):
        make("{band: fz, at: 2 N, within: -2 N}")
    # a declared force (no axis to follow) is a force or a torque, as an expression too
    with pytest.raises(TaskError, match=r"^t.yaml:9:21: detector 'd' at expects force or torque, got length$"):
        make("{band: fz, at: depth, within: 2 N}")


def test_a_declared_kinds_filter_restarts_on_entry(band):
    """A declared kind's low-pass filter starts afresh at each entry of its state: the
    first value after ``reset`` is taken as it is, not blended with the last state's."""
    d = make("{band: fz, at: 20 N, within: 1 N, lowpass: 10 Hz}")
    assert not any(feed(d, "fz", [0.0] * 10))
    d.reset(env(0.010, fz=20.0))
    assert d.update(env(0.011, fz=20.0))     # filter restarted: 20 N at once


def test_a_declared_kinds_lowpass_filters_its_signal(band):
    """A declared ``lowpass`` key filters the marker's signal: at 10 Hz a step from 0 to
    20 N reads within 1 N of 20 N once 20 N·a^k <= 1 N, a = exp(-2π·10 Hz·1 ms), the
    48th tick after the step; unfiltered, the first."""
    step = [0.0] + [20.0] * 60
    a = math.exp(-2 * math.pi * 10.0 * 1e-3)
    assert math.ceil(math.log(1 / 20) / math.log(a)) == 48
    assert feed(make("{band: fz, at: 20 N, within: 1 N, lowpass: 10 Hz}"), "fz", step).index(True) == 48
    assert feed(make("{band: fz, at: 20 N, within: 1 N}"), "fz", step).index(True) == 1   # 1 MHz


class _Level(Held):
    """A declared kind with neither ``hold`` nor ``lowpass`` among its keys."""
    kind = marker = "level"
    params = {"above": Param("force", None, "the level it rises above")}

    def update(self, env):
        s = self.signal(env)
        return self._step(env, s > self.arg("above", env), {"signal": s})


def test_a_declared_kind_without_hold_or_lowpass_fires_at_once_unfiltered(monkeypatch):
    """Without a declared ``hold`` the condition need not last (hold 0), without a
    ``lowpass`` the signal is read as it is: the first tick above the level fires."""
    monkeypatch.setitem(REGISTRY, "level", _Level)
    assert feed(make("{level: fz, above: 8 N}"), "fz", [0.0, 9.0, 9.0, 0.0, 9.0]) == [False, True, False, False, True]


def test_a_lowpass_below_1_hz_is_a_positive_frequency_and_an_edges_to_reads_signals():
    """``lowpass: 0.5 Hz`` is accepted (only zero or less is refused); an edge's ``to``
    may be an expression read each tick: 2.5 N is below ``fx + 2 N`` at fx = 1 N, not at 0."""
    assert make("{signal: fz, above: 8 N, lowpass: 0.5 Hz}").sig.fc == 0.5
    d = make("{edge: fz, falls_from: 8 N, to: 'fx + 2 N'}")
    assert feed(d, "fz", [0, 10, 2.5], fx=1.0) == [False, False, True]
    assert feed(d, "fz", [0, 10, 2.5], fx=0.0) == [False, False, False]


@pytest.mark.parametrize("spec, crossing", [("falls_from: 8 N, to: 2 N", (8.0, 1.0)),
                                            ("rises_from: 2 N, to: 8 N", (2.0, 9.0))])
def test_an_edge_arms_only_beyond_its_from_not_at_it(spec, crossing):
    """``falls_from: 8 N`` arms once the signal is above 8 N, not at 8 N (``rises_from``:
    below): a signal that starts exactly there and crosses ``to`` is no edge; a hair
    beyond, it is."""
    start, end = crossing
    assert feed(make("{edge: fz, %s}" % spec), "fz", [start, end]) == [False, False]
    beyond = start + (1e-6 if spec.startswith("falls") else -1e-6)
    assert feed(make("{edge: fz, %s}" % spec), "fz", [beyond, end]) == [False, True]


def test_change_by_is_signed_and_waits_for_its_hold():
    """``by: -11 mm`` fires on a fall of 11 mm or more, never on a rise as large (that is
    ``beyond:``), and only once the change has held for ``hold``."""
    d = make("{change: z, from: z0, by: -11 mm, hold: 2 ms}")
    d.reset(env(0, z=0.02, z0=0.02))
    assert not any(d.update(env(i * 1e-3, z=0.032, z0=0.02)) for i in range(1, 6))   # +12 mm
    assert [d.update(env(0.006 + i * 1e-3, z=0.008, z0=0.02)) for i in range(4)] == [False, False, True, False]


def test_change_by_a_positive_amount_fires_on_a_rise_of_it_only():
    """``by: 5 mm`` fires once the signal has risen 5 mm from its reference, not while
    it stays there nor on a fall (a rise is the mirror of ``by: -11 mm``)."""
    d = make("{change: z, from: entry, by: 5 mm}")
    assert feed(d, "z", [0.1, 0.1, 0.09, 0.104, 0.1051]) == [False, False, False, False, True]


@pytest.mark.parametrize("spec", [
    "{signal: rz, above: 5 deg, hysteresis: 8 deg}",   # an angle's zero is the frame's: a band
    "{signal: z0 - z, above: 1 mm, hysteresis: 2 mm}",
    "{signal: f_norm, below: 5 N, hysteresis: 8 N}",   # re-arms above 13 N
    "{signal: fz, above: 8 N, hysteresis: 7.9 N}",
    "{signal: fz, above: -2 N, hysteresis: 8 N}",      # re-arms below -10 N: the same sign
    "{signal: fz, above: depth * 1 N/mm, hysteresis: 80 N}",  # an expression: judged by no one
    # thresholds under 1 in SI, and at zero: the re-arm level stays on the threshold's side
    "{signal: fz, below: 0.5 N, hysteresis: 0.6 N}",   # re-arms above 1.1 N
    "{signal: fz, below: 0 N, hysteresis: 0.1 N}",     # re-arms above 0.1 N
    "{signal: fz, above: 0 N, hysteresis: 0.1 N}",     # re-arms below -0.1 N
    "{signal: fz, below: -0.5 N, hysteresis: 0.49 N}",  # re-arms above -0.01 N, still pulling
    "{signal: fz, above: 0.5 N, hysteresis: 0.49 N}",
])
def test_a_hysteresis_that_keeps_the_re_arm_on_the_thresholds_side_is_accepted(spec):
    """Only a hysteresis carrying a force's, torque's, speed's or magnitude's re-arm level
    to zero or past it is refused (tests/test_automata_executor_refusals.py); these load."""
    make(spec)


@pytest.mark.parametrize("signal,side,threshold,unit", [
    ("fz", "below", -0.5, "N"), ("fz", "above", 0.5, "N"), ("tz", "below", -0.5, "N*m")])
def test_a_hysteresis_of_exactly_a_small_thresholds_size_is_refused(signal, side, threshold, unit):
    """Under 1 in SI the check is the same: a hysteresis equal to the threshold's size
    carries the re-arm level to zero (refused, at the hysteresis); a hair less loads."""
    size = abs(threshold)
    spec = f"{{signal: {signal}, {side}: {threshold} {unit}, hysteresis: {size} {unit}}}"
    col = 6 + spec.index("hysteresis: ") + len("hysteresis: ")  # the spec starts at column 6
    with pytest.raises(TaskError, match=re.escape(f"t.yaml:9:{col}: detector 'd' hysteresis {size} {unit} is not "
                                                  f"smaller than its threshold {side} {threshold} {unit}: ")):
        make(spec)
    make(f"{{signal: {signal}, {side}: {threshold} {unit}, hysteresis: {size - 0.001} {unit}}}")


def test_a_hysteresis_of_zero_is_no_hysteresis():
    """``hysteresis: 0 N`` is accepted (only a negative one is refused) and behaves as
    none: a dip below the threshold restarts the hold."""
    d = make("{signal: fz, above: 8 N, hold: 3 ms, hysteresis: 0 N}")
    assert feed(d, "fz", [9, 7.9, 9, 9]) == [False, False, False, False]
    assert feed(d, "fz", [9, 9, 9, 9]) == [False, False, False, True]


def test_edge_lowpass_filters_its_signal_and_falls_from_reads_signals():
    """An edge's ``lowpass`` filters the signal before both tests (a one-tick spike to
    12 N does not arm it); ``falls_from`` may be an expression read each tick."""
    raw = make("{edge: fz, falls_from: 8 N, to: 2 N}")
    lp = make("{edge: fz, falls_from: 8 N, to: 2 N, lowpass: 10 Hz}")
    spike = [0, 12, 0, 0]
    assert feed(raw, "fz", spike) == [False, False, True, False] and not any(feed(lp, "fz", spike))
    moving = make("{edge: fz, falls_from: 'fx + 8 N', to: 2 N}")
    assert feed(moving, "fz", [0, 10, 1], fx=5.0) == [False] * 3         # 10 N never above 13 N
    assert feed(moving, "fz", [0, 14, 1], fx=5.0) == [False, False, True]


def test_change_values_name_the_signal_and_the_reference():
    d = make("{change: z, from: z0, by: -11 mm}")
    d.reset(env(0, z=0.02, z0=0.02))
    assert d.update(env(0.001, z=0.008, z0=0.02))
    assert d.values["z"] == 0.008 and d.values["z0"] == 0.02 and d.values["from"] == 0.02


def test_stall_lowpass_filters_the_speed():
    """A stall's ``lowpass`` filters the speed as well as the force: at 10 Hz a speed
    that drops from 100 mm/s to 0 reads below 1 mm/s after ln(100) / (2π·10 Hz) ≈ 73 ms,
    the 74th tick, where unfiltered it stalls on the first."""
    spec = "{stall: vx, below: 1 mm/s, force: f_norm, above: 20 N%s}"
    drop = [0.1] + [0.0] * 100
    assert feed(make(spec % ""), "vx", drop, f_norm=30.0).index(True) == 1
    assert feed(make(spec % ", lowpass: 10 Hz"), "vx", drop, f_norm=30.0).index(True) == 74


def test_a_products_hysteresis_is_in_the_unit_of_its_kind():
    """A product of quantities has the kind of its dimension (``fz * z`` is a torque):
    its threshold and hysteresis are in that kind's units, read in SI."""
    d = make("{signal: 'fz * z', above: 0.5 N*m, hold: 2 ms, hysteresis: 100 N*mm}")
    assert d.hyst == pytest.approx(0.1)
    # the dip to 0.45 (above 0.5 - 0.1) does not restart the 2 ms hold
    assert feed(d, "fz", [10, 10, 4.5, 10], z=0.1) == [False, False, True, False]


def test_a_derived_kind_signal_takes_a_threshold_of_its_own_kind_only():
    """``fz * t`` (N·s) is a kind no unit names: its threshold is an expression of the same
    dimension; a force there, or a hysteresis in another unit, is refused where written."""
    make("{signal: 'fz * t', above: '2 N * 1 s', hysteresis: 0}")
    with pytest.raises(TaskError, match=re.escape("detector 'd' above expects N*s, got force")):
        make("{signal: 'fz * t', above: 2 N}")
    with pytest.raises(TaskError, match=re.escape("hysteresis expects N*s, got N*mm")):
        make("{signal: 'fz * t', above: '2 N * 1 s', hysteresis: 100 N*mm}")


def test_a_derived_kind_signal_has_its_threshold_and_hysteresis_in_its_si_spelling():
    """``fz * vz`` (a power, N*m/s, no named kind): ``above: 2 N*m/s`` and ``hysteresis:
    500 N*mm/s`` are values of that kind, read in SI; the dip to 1.6 (above 2 - 0.5) keeps
    the 2 ms hold."""
    d = make("{signal: 'fz * vz', above: 2 N*m/s, hold: 2 ms, hysteresis: 500 N*mm/s}")
    assert d.hyst == pytest.approx(0.5)
    assert feed(d, "fz", [25, 25, 16, 25], vz=0.1) == [False, False, True, False]
    assert feed(d, "fz", [25, 25, 14, 25], vz=0.1) == [False, False, False, False]
    with pytest.raises(TaskError, match=re.escape("hysteresis expects N*m/s, got N*s")):
        make("{signal: 'fz * vz', above: 2 N*m/s, hysteresis: 1 N*s}")


def test_a_combination_names_its_parts_values_by_their_detectors():
    extra = "  hi: {signal: fz, above: 8 N}\n  moved: {change: z, from: entry, beyond: 5 mm}\n"
    both = make("{all: [hi, moved]}", extra)
    both.reset(env(0, z=0.1))
    assert both.update(env(0.001, fz=9, z=0.11))
    assert both.values["moved.change"] == pytest.approx(0.01) and both.values["hi.fz"] == 9


def test_edge_falls_to_strictly_below_and_a_timeout_of_zero_fires_at_once():
    """``falls_from: 8 N, to: 2 N`` fires below 2 N, not at it; ``after: 0 s`` is
    allowed (only a negative one is refused) and fires on the first update."""
    d = make("{edge: fz, falls_from: 8 N, to: 2 N}")
    assert feed(d, "fz", [0, 9, 2, 1.999]) == [False, False, False, True]
    t = make("{after: 0 s}")
    t.reset(env(3.0))
    assert t.update(env(3.0))


def test_change_by_fires_at_exactly_its_amount_either_way():
    """``by: 2 N`` fires on a rise of exactly 2 N, ``by: -2 N`` on a fall of exactly 2 N
    (the change reaches the amount: ``>=``, ``<=``)."""
    assert feed(make("{change: fz, from: entry, by: 2 N}"), "fz", [0.0, 1.0, 2.0]) == [False, False, True]
    assert feed(make("{change: fz, from: entry, by: -2 N}"), "fz", [0.0, -1.0, -2.0]) == [False, False, True]


def test_stall_of_an_angular_speed_with_bounds_read_each_tick():
    """A stall may watch a turning speed (``wz``, in deg/s here); its ``below`` and
    ``above`` are expressions read with the tick's signals and variables, and its values
    name every signal and variable they read."""
    text = MINIMAL.replace("depth: 9 mm}", "depth: 9 mm, w_slow: 1 deg/s}").replace(
        "detectors:\n", "detectors:\n  d: {stall: 'abs(wz)', below: w_slow, force: fz, above: 'fx + 1 N'}\n")
    d = compile_task(load_task_text(text, "t.yaml")).make_detector("d")
    slow = dict(w_slow=0.0174533)  # 1 deg/s in rad/s, as the executor's variables hold it
    d.reset(env(0.0, **slow))
    assert not d.update(env(0.0, wz=-0.02, fz=5.0, fx=3.0, **slow))    # 1.15 deg/s
    assert not d.update(env(0.001, wz=-0.01, fz=5.0, fx=4.5, **slow))  # 5 N not above 5.5 N
    assert d.update(env(0.002, wz=-0.01, fz=5.0, fx=3.0, **slow))
    assert set(d.values) >= {"wz", "w_slow", "fz", "fx", "speed", "force"}


def test_a_threshold_is_strict_at_its_value():
    """``above: 8 N`` fires above 8 N, not at it; ``below: 2 N`` below 2 N, not at it."""
    assert feed(make("{signal: fz, above: 8 N}"), "fz", [0.0, 8.0, 8.0, 8.001]) == [False, False, False, True]
    assert feed(make("{signal: fz, below: 2 N}"), "fz", [5.0, 2.0, 2.0, 1.999]) == [False, False, False, True]


def test_edge_rises_to_strictly_above_and_waits_for_its_hold():
    """``rises_from: 2 N, to: 20 N`` fires above 20 N, not at it; with ``hold: 2 ms`` it
    fires only once the signal has stayed past ``to`` for 2 ms."""
    rise = make("{edge: fz, rises_from: 2 N, to: 20 N}")
    assert feed(rise, "fz", [10, 1, 20, 20, 20.001]) == [False, False, False, False, True]
    held = make("{edge: fz, falls_from: 8 N, to: 2 N, hold: 2 ms}")
    assert feed(held, "fz", [0, 9, 1, 1, 1, 1]) == [False, False, False, False, True, False]


def test_change_and_stall_lowpass_filter_every_signal_they_read():
    """A change's ``lowpass`` filters its signal: at 10 Hz a step of 20 N reads a change
    beyond 5 N after ln(4/3) / (2π·10 Hz) ≈ 4.6 ms. A stall's filters its force as well
    as its speed: a force stepping to 30 N reads above 20 N after ln 3 / (2π·10 Hz) ≈
    17.5 ms (the ticks at 5 ms and 18 ms after the step), where unfiltered both fire on
    the step's tick."""
    step = [0.0] + [20.0] * 40
    assert feed(make("{change: fz, from: entry, beyond: 5 N}"), "fz", step).index(True) == 1
    assert feed(make("{change: fz, from: entry, beyond: 5 N, lowpass: 10 Hz}"), "fz", step).index(True) == 5
    spec = "{stall: vx, below: 1 mm/s, force: f_norm, above: 20 N%s}"
    push = [0.0] + [30.0] * 40
    assert feed(make(spec % ""), "f_norm", push, vx=0.0).index(True) == 1
    assert feed(make(spec % ", lowpass: 10 Hz"), "f_norm", push, vx=0.0).index(True) == 18
