"""`chamfer tune`: parameters checked against the task file, the objective through the
restricted evaluator, a small study end to end (resumed from its journal), --set-file."""

import math
from pathlib import Path

import pytest

from chamfer import cli, tune

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"
SPEED = "states.search.behaviour.params.speed"


def _tune(*args):
    return cli.main(["tune", str(TASK), *args])


@pytest.mark.parametrize("param, message", [
    (f"{SPEED}x=5mm/s..40mm/s", "has no parameter 'speedx'"),   # the loader's check
    (f"{SPEED}.x=5mm/s..40mm/s", "'speed' is not a section"),
    ("states.nowhere.behaviour.params.speed=5mm/s..40mm/s", "no 'nowhere' in the task file"),
    ("nosuchvariable=1..3", "no variable 'nosuchvariable'"),
    (f"{SPEED}=5..40", "the task's value is '15 mm/s'; the range is without units"),
    (f"{SPEED}=40mm/s..5mm/s", "LO must be below HI"),
    (f"{SPEED}=5mm/s..5mm/s", "LO must be below HI"),
    (f"{SPEED}=5mm/s..40N", "are different quantities"),
    (f"{SPEED}=5mm/s..1e400mm/s", "finite"),
    (f"{SPEED}=5mm/s", "expected LO..HI or a|b|c"),
    (f"{SPEED}=a|a", "two or more distinct values"),
    ("speed", "expects PATH=LO..HI"),
])
def test_bad_parameters_are_one_line_exit_2(param, message, capsys):
    assert _tune("--param", param, "--trials", "1") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err


@pytest.mark.parametrize("args, message", [
    (["--ray", "127.0.0.1:1"], "no Ray cluster at 127.0.0.1:1"),
    (["--objective", "__import__('os')"], "--objective"),
    (["--objective", "time_mean > 3"], "is a condition"),
    (["--objective", "cycle_time"], "--objective"),
    (["--min-success", "0"], "--min-success"),
    (["--out", "best.txt"], "must end in .yaml"),
    (["--out", "/nonexistent/dir/best.yaml"], "cannot write there"),
])
def test_bad_options_are_one_line_exit_2(args, message, capsys):
    assert _tune("--param", f"{SPEED}=5mm/s..40mm/s", "--trials", "1", *args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err


def test_parameters_take_the_values_units_integers_and_choices():
    root_params = tune.read_params(TASK, [f"{SPEED}=5mm/s..0.04m/s"], {})
    (p,) = root_params
    assert (p.kind, p.low, p.high, p.unit) == ("float", 5.0, 40.0, "mm/s")
    assert p.text(12.5) == "12.5 mm/s"
    assert tune.own_values(TASK, root_params) == {SPEED: pytest.approx(15.0)}
    # a value the file leaves at the skill's default: searchable (as --set writes it),
    # in the units the skill declares, but the task's own values are not a candidate
    pitch = "states.search.behaviour.params.pitch"
    (q,) = tune.read_params(TASK, [f"{pitch}=3mm..6mm"], {})
    assert (q.kind, q.low, q.high, q.unit) == ("float", 3.0, 6.0, "mm")
    assert tune.own_values(TASK, [p, q]) is None
    with pytest.raises(tune.TuneError, match="pitch expects m, got a plain number"):
        tune.read_params(TASK, [f"{pitch}=3..6"], {})


def test_the_objective_is_an_expression_over_the_statistics():
    stats = {"time_mean": 4.0, "time_p95": 6.0, "time_std": 1.0, "peak_force_mean": 20.0,
             "success_rate": 1.0}
    assert tune.Objective("0.8 * time_mean + 0.2 * peak_force_mean")(stats) == pytest.approx(7.2)
    assert tune.Objective(None)(stats) == 4.0
    assert tune.Objective("time_p95")(stats | {"time_p95": math.nan}) == math.inf


def test_statistics_count_failures_at_the_time_limit_only_for_the_optimiser():
    rs = [{"outcome": "accept", "sim_time": 4.0, "peak_force": 10.0},
          {"outcome": "accept", "sim_time": 6.0, "peak_force": 20.0},
          {"outcome": "timeout", "sim_time": 30.0, "peak_force": 12.0}]
    s = tune.statistics_of(rs)
    assert (s["time_mean"], s["peak_force_mean"], s["success_rate"]) == (5.0, 15.0, pytest.approx(2 / 3))
    assert tune.statistics_of(rs, max_time=60.0)["time_mean"] == pytest.approx(70.0 / 3)


def test_min_success_decides_feasibility_and_the_optimiser_sees_failures_at_the_limit():
    row = {"controller": "nac", "fault": "", "fault_by": "", "last_event": "", "assembled": None, "audit": ""}
    rs = [row | {"outcome": "accept", "sim_time": 4.0, "peak_force": 10.0, "last_state": "accept"},
          row | {"outcome": "timeout", "sim_time": 30.0, "peak_force": 12.0, "last_state": "search"}]
    for min_success, feasible in ((1.0, False), (0.5, True)):
        setup = tune.Setup(str(TASK), [], tune.Objective(None), 2, 1, min_success, time_limit=60.0)
        c = setup.judge({}, rs)
        assert c.feasible is feasible and c.objective == 4.0   # over the successes, as reported
        assert setup.penalised(c) == (4.0 if feasible else 32.0)   # (4 + 60) / 2 when infeasible
        assert c.failure == "timeout in search (1)"


def test_confirmation_writes_only_values_that_did_at_least_as_well():
    def cand(rate, t):
        stats = {"time_mean": t, "time_p95": t, "time_std": 0.0, "peak_force_mean": 1.0,
                 "success_rate": rate}
        return tune.Candidate({}, stats, t, True)
    assert tune.at_least_as_good(cand(1.0, 3.0), cand(1.0, 4.0))
    assert not tune.at_least_as_good(cand(1.0, 4.5), cand(1.0, 4.0))    # slower
    assert not tune.at_least_as_good(cand(0.9, 3.0), cand(1.0, 4.0))    # fewer successes
    assert tune.at_least_as_good(cand(1.0, 5.0), cand(0.9, 4.0))        # more successes
    assert tune.at_least_as_good(cand(0.5, 5.0), cand(0.0, math.inf))
    assert not tune.at_least_as_good(cand(0.0, math.inf), cand(0.0, math.inf))   # nothing to write


def test_set_file_is_read_as_overrides_and_set_wins(tmp_path):
    f = tmp_path / "best.yaml"
    p = tune.Param(SPEED, "float", 5.0, 40.0, "mm/s")
    tune.write_best(f, [p], {SPEED: 22.5}, ["a comment"])
    assert tune.read_set_file(str(f)) == {SPEED: "22.5 mm/s"}
    assert cli._parse_sets([f"{SPEED}=30 mm/s"], [str(f)]) == {SPEED: "30 mm/s"}
    (tmp_path / "bad.yaml").write_text("- a\n- b\n")
    with pytest.raises(cli._Exit, match="expects a mapping"):
        cli._parse_sets([], [str(tmp_path / "bad.yaml")])


def test_a_small_study_finds_values_confirms_them_and_resumes(tmp_path, capsys):
    journal, best = tmp_path / "s.journal", tmp_path / "best.yaml"
    common = ["--param", f"{SPEED}=10mm/s..30mm/s", "--seeds", "1", "--seed", "3", "--jobs", "1",
              "--storage", str(journal), "--out", str(best), "--confirm", "1"]
    assert _tune("--trials", "2", *common) == 0
    out = capsys.readouterr().out
    assert "2 candidates" in out and "confirmation on fresh seeds 4..4" in out
    assert "tuned " in out and "task's own" in out
    if best.exists():   # written only when it did at least as well on seed 4
        assert SPEED in tune.read_set_file(str(best))
    assert _tune("--trials", "3", *common) == 0   # resumed: one more candidate
    assert "3 candidates" in capsys.readouterr().out
    assert _tune("--trials", "3", *common[:-4], "--seeds", "2") == 2   # other settings
    assert "was made with other settings" in capsys.readouterr().err


def test_tune_plot_draws_objective_and_importance(tmp_path):
    import optuna

    from chamfer.plots import plot_study

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    for _ in range(8):
        t = study.ask()
        a, b = t.suggest_float("x.a", 0, 1), t.suggest_float("y.a", 0, 1)
        t.set_user_attr("feasible", a > 0.2)
        t.set_user_attr("objective", 3 * a + b)
        study.tell(t, 3 * a + b)
    plot_study(study, "time_mean", tmp_path / "t.png")
    assert (tmp_path / "t.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


class _Scripted:
    """A pool that runs no simulation: a trial accepts in 5 s, or 4 s with overrides
    (the tuned values), and the seeds it was asked for are recorded."""

    workers = 1

    def __init__(self):
        self.ran = []

    def map(self, fn, trials):
        for i, t in enumerate(trials):
            self.ran.append(t.seed)
            yield i, {"controller": "nac", "trial": t.index, "seed": t.seed, "outcome": "accept",
                      "sim_time": 4.0 if t.overrides else 5.0, "wall_time": 1.0, "peak_force": 20.0,
                      "fault": "", "fault_by": "", "last_event": "", "last_state": "accept"}


def test_a_stored_confirmation_keeps_its_trials_and_a_resumed_one_runs_only_the_rest(tmp_path):
    params = tune.read_params(str(TASK), [f"{SPEED}=10mm/s..30mm/s"], {})
    setup = tune.Setup(str(TASK), params, tune.Objective("time_mean"), seeds=1, seed=3)
    study = tune.Study(setup, storage=str(tmp_path / "s.journal"))
    best = tune.Candidate({SPEED: 20.0}, {}, 4.0, True, number=0)
    pool = _Scripted()
    first = pool.map

    def interrupted(fn, trials):   # Ctrl-C after three of the eight trials, seed by seed
        for n, item in enumerate(first(fn, trials)):
            if n == 3:
                raise KeyboardInterrupt
            yield item

    pool.map = interrupted
    with pytest.raises(KeyboardInterrupt):
        tune.confirm(setup, best, 4, 10, pool, progress=None, study=study)
    assert pool.ran == [10, 10, 11, 11]
    pool.map, pool.ran = first, []
    again = tune.Study(setup, storage=str(tmp_path / "s.journal"))   # the same command again
    tuned, own = tune.confirm(setup, best, 4, 10, pool, progress=None, study=again)
    assert pool.ran == [11, 12, 12, 13, 13]   # the rest
    assert (tuned.stats["success_rate"], tuned.objective, own.objective) == (1.0, 4.0, 5.0)
    pool.ran = []
    other = tune.Candidate({SPEED: 25.0}, {}, 4.0, True, number=1)   # another best: own kept
    tune.confirm(setup, other, 4, 10, pool, progress=None, study=again)
    assert pool.ran == [10, 11, 12, 13]


def test_a_resumed_study_proposes_new_candidates_not_its_first_ones_again(tmp_path):
    params = tune.read_params(str(TASK), [f"{SPEED}=10mm/s..30mm/s"], {})
    setup = tune.Setup(str(TASK), params, tune.Objective("time_mean"), seeds=1, seed=3)
    journal = str(tmp_path / "s.journal")
    tune.Study(setup, storage=journal).run(3, _Scripted(), progress=None)
    study = tune.Study(setup, storage=journal)
    study.run(6, _Scripted(), progress=None)
    speeds = [t.params[SPEED] for t in study.completed()]
    assert len(speeds) == 6 and len(set(speeds)) == 6, speeds


def test_the_values_file_says_which_expressions_it_replaces_and_what_they_read(tmp_path):
    from chamfer.automata.source import parse_yaml

    text = """\
variables:
  wrist_k: {robot: max_stiffness.rz}
  pilot: {scene: pilot_length}
  turn: 3 rad/s
states:
  deep:
    entry: ["turn = 3 rad/s * min(1, wrist_k / (40 N*m/rad))"]
behaviours:
  twist: {skill: twist_spiral, params: {turn_speed: turn, pitch: 0.3 mm}, force: {z: -20 N}}
detectors:
  centred: {signal: z, above: 0.5 * pilot}
"""
    task = tmp_path / "t.yaml"
    task.write_text(text)
    root = parse_yaml(text, str(task))
    specs = ["behaviours.twist.params.turn_speed=3rad/s..10rad/s", "detectors.centred.above=0.9mm..1.5mm",
             "behaviours.twist.params.pitch=0.2mm..0.4mm", "behaviours.twist.force.z=-45N..-20N"]
    params = [tune.parse_param(s, root) for s in specs]
    assert tune.replaced_expressions(str(task), params) == [
        # `turn` is a plain 3 rad/s, but an entry sets it from the wrist's stiffness
        "replaces behaviours.twist.params.turn_speed: 'turn' in the task file, which reads "
        "the robot (wrist_k), with a constant",
        "replaces detectors.centred.above: '0.5 * pilot' in the task file, which reads the "
        "scene (pilot), with a constant"]


TUNED = sorted((Path(__file__).parent.parent / "tasks" / "tuned").glob("*.yaml"))


@pytest.mark.parametrize("values", TUNED, ids=lambda p: p.name)
def test_the_shipped_tuned_values_apply_to_their_task_file(values):
    # docs/tuning.md measures tasks/X.yaml with --set-file tasks/tuned/X.yaml: every path
    # must still be one the task file has, in units it takes
    overrides = tune.read_set_file(str(values))
    assert overrides
    from chamfer.automata import load_task

    load_task(values.parent.parent / values.name, overrides)


def test_a_confirmation_of_the_tasks_own_values_runs_their_trials_once():
    """The best candidate is what the file says (15 mm/s, given as 15.0000001: the same
    override text): the confirmation runs the task's own trials once and judges both
    rows on them; another value runs both sets."""
    params = tune.read_params(str(TASK), [f"{SPEED}=10mm/s..30mm/s"], {})
    setup = tune.Setup(str(TASK), params, tune.Objective("time_mean"), seeds=1, seed=3)
    pool = _Scripted()
    tuned, own = tune.confirm(setup, tune.Candidate({SPEED: 15.0000001}, {}, 4.0, True, number=0),
                              3, 10, pool, progress=None)
    assert pool.ran == [10, 11, 12]
    assert tuned.values == {SPEED: 15.0000001} and own.values == {}
    assert tuned.stats == own.stats and (tuned.objective, own.objective) == (5.0, 5.0)
    rows = tune.format_confirmation(tuned, own, 3).splitlines()   # the same figures in both rows
    assert rows[0].split(None, 1)[1].lstrip() == rows[1].removeprefix("  task's own").lstrip()
    pool.ran = []
    tune.confirm(setup, tune.Candidate({SPEED: 15.1}, {}, 4.0, True, number=1), 3, 10, pool, progress=None)
    assert pool.ran == [10, 10, 11, 11, 12, 12]
    # an override of the path is what the task's own trials run: 15 mm/s is then not it
    over = tune.Setup(str(TASK), params, tune.Objective("time_mean"), seeds=1, seed=3,
                      overrides={SPEED: "20 mm/s"})
    assert over.as_written({SPEED: 20.0}) and not over.as_written({SPEED: 15.0})
