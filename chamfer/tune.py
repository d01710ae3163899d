"""`chamfer tune`: search a task's parameters for the shortest cycle under a success
constraint.

A parameter is any value ``--set`` reaches (a variable or a dotted path), with a range in
the value's own units (``speed=5mm/s..40mm/s``), an integer range (``passes=1..4``) or a
choice (``law=nac|implicit``). Optuna proposes candidates (TPE, or CMA-ES); each runs the
same ``seeds`` trials (common random numbers: candidates differ by their values, not by
their luck), and its statistics (time_mean, time_p95, time_std, peak_force_mean,
success_rate; seconds, newtons, a fraction) feed the objective, an expression of the
task language's restricted evaluator. A candidate below ``min_success`` is infeasible:
the optimiser sees its times with each failure counted as the full time limit.

After the search the best candidate and the task's own values meet again on fresh
seeds (held-out confirmation); the tuned values are written only if they are at least
as good there.
"""

from __future__ import annotations

import math
import statistics
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from chamfer.automata import TaskError, load_task
from chamfer.automata.errors import ExpressionError
from chamfer.automata.expressions import compile_expr
from chamfer.automata.source import apply_includes, parse_yaml, read_text, value_at
from chamfer.automata.units import UnitError, lookup_unit, parse_quantity

from . import sweep
from .files import write_whole
from .progress import Progress

STATS = ("time_mean", "time_p95", "time_std", "peak_force_mean", "success_rate")


class TuneError(ValueError):
    """Bad input to `chamfer tune`: one line for the user."""


@dataclass(frozen=True)
class Param:
    """One searched value: ``kind`` float (``low``..``high`` in ``unit``), int, or choice."""

    path: str
    kind: str
    low: float = 0.0
    high: float = 0.0
    unit: str = ""
    choices: tuple[str, ...] = ()

    def suggest(self, trial):
        if self.kind == "float":
            return trial.suggest_float(self.path, self.low, self.high)
        if self.kind == "int":
            return trial.suggest_int(self.path, int(self.low), int(self.high))
        return trial.suggest_categorical(self.path, list(self.choices))

    def text(self, value, digits: int = 6) -> str:
        """The override text of a value (what --set would be given)."""
        if self.kind == "float":
            return f"{value:.{digits}g} {self.unit}".strip()
        return str(value)

    def spec(self) -> str:
        if self.kind == "choice":
            return f"{self.path}={'|'.join(self.choices)}"
        return f"{self.path}={self.low:g}{self.unit}..{self.high:g}{self.unit}"


def parse_param(text: str, root) -> Param:
    """``PATH=LO..HI`` or ``PATH=a|b|c``, checked against the value it replaces in the
    task's located tree ``root`` (its units, that the path exists)."""
    path, sep, rng = text.partition("=")
    path = path.strip()
    if not sep or not path or not rng.strip():
        raise TuneError(f"--param expects PATH=LO..HI or PATH=a|b|c, got {text!r}")
    try:
        current = value_at(root, path)
    except TaskError as e:
        current = _unwritten(root, path, e)
    if "|" in rng:
        choices = tuple(c.strip() for c in rng.split("|"))
        if len(set(choices)) < 2 or not all(choices):
            raise TuneError(f"--param {path}: a choice needs two or more distinct values, got {rng!r}")
        return Param(path, "choice", choices=choices)
    lo_text, dots, hi_text = rng.partition("..")
    if not dots:
        raise TuneError(f"--param {path}: expected LO..HI or a|b|c, got {rng!r}")
    try:
        lo, hi = parse_quantity(lo_text.strip()), parse_quantity(hi_text.strip())
    except UnitError as e:
        raise TuneError(f"--param {path}: {e}") from None
    if lo.kind != hi.kind:
        raise TuneError(f"--param {path}: {lo_text.strip()!r} and {hi_text.strip()!r} are different quantities")
    if not (math.isfinite(lo.value) and math.isfinite(hi.value)):
        raise TuneError(f"--param {path}: the range must be finite")
    if lo.value >= hi.value:
        raise TuneError(f"--param {path}: LO must be below HI, got {rng!r}")
    try:   # the value replaced, where it is a plain quantity (not an expression)
        now = None if current is None else parse_quantity(current)
    except UnitError:
        now = None
    if now is not None and now.kind != lo.kind and not (now.kind == "number" and now.value == 0):
        has = f"is {current!r}" if now.unit else "is a plain number"
        want = f"in {lo.unit}" if lo.unit else "without units"
        raise TuneError(f"--param {path}: the task's value {has}; the range is {want}")
    if lo.kind == "number" and all(float(t).is_integer() and "." not in t and "e" not in t.lower()
                                   for t in (lo_text.strip(), hi_text.strip())):
        return Param(path, "int", lo.value, hi.value)
    # searched in the unit written (a range in mm/s is sampled, and shown, in mm/s)
    unit = lo.unit or hi.unit
    factor = lookup_unit(unit)[0] if unit else 1.0
    return Param(path, "float", lo.value / factor, hi.value / factor, unit)


def _unwritten(root, path: str, missing: TaskError) -> None:
    """A value the file leaves at its default (a skill's ``pitch`` not written): --set
    writes it into its section, so it may be searched too; the loader, run at both ends
    of the range, checks the name and its units. Any other missing path is refused."""
    section, dot, _ = path.rpartition(".")
    try:
        if dot and isinstance(value_at(root, section), dict):
            return None
    except TaskError:
        pass
    raise TuneError(str(missing).removeprefix(f"<override {path}>:1:1: ")) from None


@dataclass
class Candidate:
    values: dict[str, object]
    stats: dict[str, float]
    objective: float            # over the successes (as reported)
    feasible: bool
    number: int = -1            # the Optuna trial number
    results: list[dict] = field(default_factory=list)

    @property
    def failure(self) -> str:
        """The most common way its trials failed, with the count ('' when none did)."""
        return sweep.summarise(self.results)[0]["common_failure"] if self.results else ""


class Objective:
    """The objective expression over a candidate's statistics."""

    def __init__(self, text: str | None):
        self.text = text or "time_mean"
        try:
            self._expr = compile_expr(self.text, {n: "number" for n in STATS})
        except ExpressionError as e:
            raise TuneError(f"--objective {self.text!r}: {e}") from None
        if self._expr.kind == "bool":
            raise TuneError(f"--objective {self.text!r} is a condition, not a number")

    def __call__(self, stats: dict[str, float]) -> float:
        if any(not math.isfinite(stats[n]) for n in self._expr.names):
            return math.inf
        try:
            v = float(self._expr(dict(stats)))
        except (ArithmeticError, TypeError, ValueError):
            return math.inf
        return v if math.isfinite(v) else math.inf


def statistics_of(results: list[dict], max_time: float | None = None) -> dict[str, float]:
    """A candidate's statistics over its trials: times and forces over the successes; with
    ``max_time``, every trial counts and a failure takes the full time limit (the
    optimiser's view of an infeasible candidate)."""
    ok = [r for r in results if r["outcome"] == "accept"]
    if max_time is None:
        times, peaks = [r["sim_time"] for r in ok], [r["peak_force"] for r in ok]
    else:
        times = [r["sim_time"] if r["outcome"] == "accept" else max_time for r in results]
        peaks = [r["peak_force"] if math.isfinite(r["peak_force"]) else 0.0 for r in results]
    nan = math.nan
    return {"time_mean": statistics.fmean(times) if times else nan,
            "time_p95": _percentile(times, 0.95) if times else nan,
            "time_std": statistics.pstdev(times) if len(times) > 1 else (0.0 if times else nan),
            "peak_force_mean": statistics.fmean(peaks) if peaks else nan,
            "success_rate": len(ok) / len(results) if results else 0.0}


def _percentile(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    k = (len(xs) - 1) * q
    lo = math.floor(k)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


@dataclass
class Setup:
    """What a tuning run is: the task file, what varies (``params``, from
    ``read_params``), how a candidate is judged (``objective`` over its statistics, and
    ``min_success``, a fraction), ``seeds`` trials per candidate from ``seed`` (the same
    for every candidate), ``overrides``, law, robot and ``max_time`` (s) as a sweep's."""

    task: str
    params: list[Param]
    objective: Objective
    seeds: int
    seed: int
    min_success: float = 1.0
    overrides: dict[str, str] = field(default_factory=dict)
    controller: str | None = None
    robot: str | None = None
    max_time: float | None = None
    time_limit: float = 120.0   # the task's max_time, for the optimiser's penalty

    def overrides_of(self, values: dict[str, object]) -> dict[str, str]:
        by_path = {p.path: p for p in self.params}
        return self.overrides | {k: by_path[k].text(v) for k, v in values.items()}

    def trials(self, values: dict[str, object], seed: int, n: int) -> list[sweep.Trial]:
        return sweep.plan(self.task, [self.controller], n, seed, self.overrides_of(values),
                          self.max_time, self.robot)

    def as_written(self, values: dict[str, object]) -> bool:
        """Whether ``values``' overrides leave the task as its own trials run it (each
        reads as the value it replaces, an override's or the file's): then their trials
        are the task's own."""
        root, by_path = _tree(self.task), {p.path: p for p in self.params}
        for path, v in values.items():
            try:
                written = self.overrides[path] if path in self.overrides else value_at(root, path)
            except TaskError:   # left at the skill's default
                return False
            if not _same_value(by_path[path].text(v), written):
                return False
        return True

    def judge(self, values, results: list[dict], number: int = -1) -> Candidate:
        stats = statistics_of(results)
        return Candidate(values, stats, self.objective(stats),
                         stats["success_rate"] >= self.min_success - 1e-12, number, results)

    def penalised(self, c: Candidate) -> float:
        """The optimiser's value: the objective; for an infeasible candidate, over every
        trial with the failures at the full time limit (worse than any success)."""
        if c.feasible:
            return c.objective
        v = self.objective(statistics_of(c.results, self.max_time or self.time_limit))
        return v if math.isfinite(v) else 1e9

    def spec(self) -> dict:
        """What must match to resume a stored study."""
        return {"task": str(Path(self.task).resolve()), "params": [p.spec() for p in self.params],
                "objective": self.objective.text, "seeds": self.seeds, "seed": self.seed,
                "min_success": self.min_success, "overrides": self.overrides,
                "controller": self.controller, "robot": self.robot, "max_time": self.max_time}


def _tree(task: str):
    """The task file as written (its includes applied, no overrides): a located tree."""
    file = str(task)
    root = parse_yaml(read_text(task, file), file)
    apply_includes(root, file)
    return root


def read_params(task: str, specs: list[str], overrides: dict[str, str]) -> list[Param]:
    """Parse every ``--param`` against the task file, then load the task at each range's
    ends (the loader's own checks: units a skill expects, sign, limits)."""
    root = _tree(task)
    params = [parse_param(s, root) for s in specs]
    if len({p.path for p in params}) != len(params):
        raise TuneError("--param: a path is given twice")
    for p in params:
        ends = p.choices if p.kind == "choice" else (p.low, p.high)
        for v in ends:
            try:
                load_task(task, overrides | {p.path: p.text(v)})
            except TaskError as e:
                raise TuneError(f"--param {p.spec()}: at {p.text(v)}: {e}") from None
    return params


def _same_value(text: str, written) -> bool:
    """An override's text and the value it replaces read as the same: one SI value of
    one kind, or (names, expressions) the same text."""
    try:
        a, b = parse_quantity(text), parse_quantity(written)
    except UnitError:
        return str(text).strip() == str(written).strip()
    return (a.value, a.kind) == (b.value, b.kind)


def own_values(task: str, params: list[Param]) -> dict[str, object] | None:
    """The task's own values as a candidate, when each lies in its range (it is tried
    first, so the search starts from what the author wrote)."""
    root = _tree(task)
    out = {}
    for p in params:
        try:
            v = value_at(root, p.path)
        except TaskError:   # left at the skill's default: no own candidate
            return None
        if p.kind == "choice":
            if str(v) not in p.choices:
                return None
            out[p.path] = str(v)
            continue
        try:
            q = parse_quantity(v)
        except UnitError:
            return None
        if p.kind == "int":
            if not (q.kind == "number" and q.value.is_integer() and p.low <= q.value <= p.high):
                return None
            out[p.path] = int(q.value)
        else:
            x = q.value / (lookup_unit(p.unit)[0] if p.unit else 1.0)
            if not p.low <= x <= p.high:
                return None
            out[p.path] = x
    return out


class Study:
    """An Optuna study over a ``Setup``, run in batches on a ``chamfer.pool`` (what
    ``chamfer tune`` drives).

    Parameters:
        setup: the task, the parameters that vary and the objective.
        sampler: ``tpe`` or ``cmaes``.
        storage: an Optuna journal file, to resume a study (``--storage``).
        name: the study's name in that file (default the task's stem).

    Raises:
        TuneError: a bad sampler or storage, or a stored study made with other settings.

    Example (workers are spawned processes: a script runs this under ``if __name__ ==
    "__main__":``)::

        from chamfer import tune
        from chamfer.pool import make_pool

        speed = "states.search.behaviour.params.speed=5mm/s..40mm/s"
        params = tune.read_params("tasks/peg_in_hole.yaml", [speed], {})
        setup = tune.Setup("tasks/peg_in_hole.yaml", params, tune.Objective("time_mean"),
                           seeds=5, seed=1)
        study, pool = tune.Study(setup), make_pool(2)
        try:
            study.run(20, pool)
            best = study.best(1)         # the best feasible Candidate (values, stats, objective)
            if best:
                tuned, own = tune.confirm(setup, best[0], 10, seed=1000, pool=pool)
        finally:
            pool.close()
    """

    def __init__(self, setup: Setup, sampler: str = "tpe", storage: str | None = None,
                 name: str | None = None):
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.setup = setup
        self._optuna = optuna
        if sampler not in ("tpe", "cmaes"):
            raise TuneError(f"--sampler must be tpe or cmaes, got {sampler!r}")
        store = None
        if storage:
            from optuna.storages import JournalStorage
            from optuna.storages.journal import JournalFileBackend

            try:
                store = JournalStorage(JournalFileBackend(str(storage)))
            except OSError as e:
                raise TuneError(f"--storage {storage}: {e.strerror or e}") from None
        self.name = name or Path(setup.task).stem
        self.study = optuna.create_study(study_name=self.name, storage=store,
                                         sampler=_sampler(sampler, setup, 0),
                                         direction="minimize", load_if_exists=True)
        if self.study.trials:   # resumed: seeded as at the start, it would propose the same again
            self.study.sampler = _sampler(sampler, setup, len(self.study.trials))
        spec = self.study.user_attrs.get("spec")
        if spec is None:
            self.study.set_user_attr("spec", setup.spec())
        elif spec != setup.spec():
            raise TuneError(f"--storage {storage}: study {self.name!r} was made with other settings "
                            f"({_difference(spec, setup.spec())}); use another --study name")
        for t in self.study.get_trials(deepcopy=False):   # cut off by Ctrl-C last time
            if t.state == optuna.trial.TrialState.RUNNING:
                self.study.tell(t.number, state=optuna.trial.TrialState.FAIL)

    def completed(self) -> list:
        return self.study.get_trials(deepcopy=False, states=(self._optuna.trial.TrialState.COMPLETE,))

    def run(self, n: int, pool, progress=sys.stderr) -> None:
        """Until the study holds ``n`` completed candidates (a resumed study counts its
        earlier ones); candidates in batches that keep the pool's workers busy."""
        setup = self.setup
        if not self.study.trials:
            own = own_values(setup.task, setup.params)
            if own is not None:
                self.study.enqueue_trial(own)
        left = n - len(self.completed())
        batch = max(1, math.ceil(pool.workers / setup.seeds))
        with Progress(max(left, 0), "candidates", progress) as bar:
            while left > 0:
                asked = [self.study.ask() for _ in range(min(batch, left))]
                values = [{p.path: p.suggest(t) for p in setup.params} for t in asked]
                trials = [tr for v in values for tr in setup.trials(v, setup.seed, setup.seeds)]
                results = sweep.execute(trials, pool=pool, progress=None)
                for k, (t, v) in enumerate(zip(asked, values)):
                    c = setup.judge(v, results[k * setup.seeds:(k + 1) * setup.seeds], t.number)
                    for name, x in c.stats.items():
                        t.set_user_attr(name, x if math.isfinite(x) else None)
                    t.set_user_attr("objective", c.objective if math.isfinite(c.objective) else None)
                    t.set_user_attr("feasible", c.feasible)
                    t.set_user_attr("failure", c.failure)   # why, when a trial did not succeed
                    self.study.tell(t, setup.penalised(c))
                    bar.advance(success=c.feasible)
                left -= len(asked)
                best = self.best(1)
                if best:
                    bar.describe(f"best {best[0].objective:.3g}")

    def best(self, k: int = 5) -> list[Candidate]:
        """The ``k`` best feasible candidates (the study's record of them)."""
        out = []
        for t in self.completed():
            a = t.user_attrs
            if a.get("feasible") and a.get("objective") is not None:
                stats = {n: (math.nan if a.get(n) is None else a[n]) for n in STATS}
                out.append(Candidate(dict(t.params), stats, a["objective"], True, t.number))
        return sorted(out, key=lambda c: (c.objective, c.number))[:k]


def _sampler(name: str, setup: Setup, done: int):
    """Optuna's sampler, seeded by the study's seed and the candidates it has already
    proposed (a resumed study goes on where it stopped, not from its first draws)."""
    import optuna

    seed = (setup.seed + 1_000_003 * done) % 2**32   # done 0: the seed itself
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=seed, constant_liar=True,
                                      n_startup_trials=max(5, 2 * len(setup.params)))


def _difference(a: dict, b: dict) -> str:
    keys = [k for k in b if a.get(k) != b[k]]
    return ", ".join(f"{k}: {a.get(k)!r} then, {b[k]!r} now" for k in keys)[:300]


def confirm(setup: Setup, best: Candidate, n: int, seed: int, pool, progress=sys.stderr,
            study: Study | None = None) -> tuple[Candidate, Candidate]:
    """The best candidate and the task's own values on ``n`` fresh seeds from ``seed``.
    With ``study`` (a stored one, ``--storage``), each trial is kept in it as it finishes
    and the same confirmation again runs only the trials not kept yet (the task's own
    values' trials serve any candidate)."""
    own = [replace(t, index=n + t.index) for t in setup.trials({}, seed, n)]
    own_keys = [f"confirm:own:{t.seed}" for t in own]
    if setup.as_written(best.values):   # the task's own values won: their trials serve both
        keys, pairs = own_keys * 2, list(zip(own, own_keys))
    else:
        tuned = setup.trials(best.values, seed, n)
        keys = [f"confirm:{best.number}:{t.seed}" for t in tuned] + own_keys
        # seed by seed, the tuned values then the task's own: stopped early, both have
        # met the same seeds
        pairs = [x for both in zip(zip(tuned, keys[:n]), zip(own, own_keys)) for x in both]
    kept = study.study.user_attrs if study is not None else {}
    results = {k: kept[k] for k in keys if k in kept}
    todo = [(t, k) for t, k in pairs if k not in results]
    key_of = {t.index: k for t, k in todo}

    def keep(r: dict) -> None:
        results[key_of[r["trial"]]] = r
        if study is not None and r["outcome"] != "error":   # a lost trial runs again
            study.study.set_user_attr(key_of[r["trial"]], r)

    sweep.execute([t for t, _ in todo], pool=pool, progress=progress, on_result=keep)
    ordered = [results[k] for k in keys]
    return setup.judge(best.values, ordered[:n]), setup.judge({}, ordered[n:])


def at_least_as_good(tuned: Candidate, own: Candidate) -> bool:
    """As many successes (and one at least: values that never succeeded there are no
    result, even where the task's own did no better), and an objective no worse (where
    the task's own has one)."""
    t_ok, o_ok = tuned.stats["success_rate"], own.stats["success_rate"]
    if t_ok < o_ok or t_ok == 0:
        return False
    return t_ok > o_ok or not math.isfinite(own.objective) or tuned.objective <= own.objective


def short_names(paths: list[str]) -> list[str]:
    """The shortest tails of dotted paths that still tell them apart, without the
    structural words (``behaviours.twist.force.z`` -> ``twist.z`` beside ``spiral_search.z``)."""
    skip = {"states", "behaviours", "behaviour", "params", "force", "variables"}
    parts = [[w for w in p.split(".") if w not in skip] or p.split(".") for p in paths]
    k = 1
    while k < max(map(len, parts), default=1):
        names = [".".join(ws[-k:]) for ws in parts]
        if len(set(names)) == len(names):
            return names
        k += 1
    return [".".join(ws) for ws in parts]


def format_best(params: list[Param], best: list[Candidate], objective: str) -> str:
    names = short_names([p.path for p in params])
    cells = [[p.text(c.values[p.path], digits=4) for p in params] for c in best]
    w = [max(len(n), *(len(row[i]) for row in cells)) + 2 for i, n in enumerate(names)]
    head = f"{'#':>5}" + "".join(f"{n:>{x}}" for n, x in zip(names, w)) + \
        f"{'success':>9}{'time mean':>11}{'p95':>9}{'peak F':>9}  {objective}"
    lines = [head, "-" * len(head)]
    for c, row in zip(best, cells):
        s = c.stats
        lines.append(f"{c.number:>5}" + "".join(f"{v:>{x}}" for v, x in zip(row, w)) +
                     f"{s['success_rate']:>9.0%}{s['time_mean']:>9.2f} s{s['time_p95']:>7.2f} s"
                     f"{s['peak_force_mean']:>7.1f} N  {c.objective:.4g}")
    return "\n".join(lines)


def format_confirmation(tuned: Candidate, own: Candidate, n: int) -> str:
    def row(name, c):
        s = c.stats
        ok = round(s["success_rate"] * n)
        t = "-" if not math.isfinite(s["time_mean"]) else f"{s['time_mean']:.2f} s"
        p = "-" if not math.isfinite(s["time_p95"]) else f"{s['time_p95']:.2f} s"
        why = f"   most common failure: {c.failure}" if c.failure else ""
        return f"  {name:<12}{ok:>4}/{n:<4}{t:>10}{p:>10}   objective {c.objective:.4g}{why}"
    return "\n".join([row("tuned", tuned), row("task's own", own)])


def replaced_expressions(task: str, params: list[Param]) -> list[str]:
    """What a values file takes away from the task file: each tuned value the file writes
    as an expression or a variable (not a plain quantity) becomes a constant, and one
    that reads the robot, directly or through a variable an action sets from it (``turn =
    3 rad/s * min(1, wrist_k / …)``), stops following the robot it runs on."""
    import re

    root = _tree(task)
    variables = root.get("variables") or {}
    robot = {n for n, v in variables.items() if isinstance(v, dict) and "robot" in v}
    scene = {n for n, v in variables.items() if isinstance(v, dict) and "scene" in v}
    words = lambda text: set(re.findall(r"[A-Za-z_]\w*", text))
    assigned: dict[str, set[str]] = {}   # variable -> the names its actions read

    def walk(node):
        if isinstance(node, str):
            m = re.match(r"\s*([A-Za-z_]\w*)\s*[-+*/]?=(?!=)(.*)", node)
            if m:
                assigned.setdefault(m.group(1), set()).update(words(m.group(2)))
        elif isinstance(node, dict):
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(root)
    out = []
    for p in params:
        try:
            v = value_at(root, p.path)
        except TaskError:   # left at its default: nothing replaced
            continue
        if p.kind == "choice" or not isinstance(v, str):   # a name or a plain number
            continue
        try:
            parse_quantity(v)
            continue
        except UnitError:
            pass
        names = words(v)
        reads = names | {w for n in names for w in assigned.get(n, ())}
        what = ("reads the robot (" + ", ".join(sorted(reads & robot)) + ")" if reads & robot else
                "reads the scene (" + ", ".join(sorted(reads & scene)) + ")" if reads & scene else "an expression")
        out.append(f"replaces {p.path}: {v!r} in the task file, which {what}, with a constant"
                   if reads & (robot | scene) else f"replaces {p.path}: {v!r} in the task file with a constant")
    return out


def command_of(args) -> str:
    """The `chamfer tune` command that makes this study (and, with its --storage,
    resumes it), for the header of the values it writes."""
    import shlex

    words = ["chamfer", "tune", args.task, *(w for p in args.param for w in ("--param", p)),
             "--trials", args.trials, "--seeds", args.seeds]
    for flag, value, default in (("--seed", args.seed, None), ("--objective", args.objective, None),
                                 ("--min-success", args.min_success, 1.0), ("--sampler", args.sampler, "tpe"),
                                 ("--confirm", args.confirm, None), ("--controller", args.controller, None),
                                 ("--robot", args.robot, None), ("--max-time", args.max_time, None),
                                 ("--jobs", args.jobs, None), ("--storage", args.storage, None),
                                 ("--study", args.study, None)):
        if value is not None and value != default:
            words += [flag, value]
    words += [w for f in args.set_file for w in ("--set-file", f)] + [w for v in args.set for w in ("--set", v)]
    return " ".join(shlex.quote(str(w)) for w in words)


def write_best(path: Path, params: list[Param], values: dict, header: list[str]) -> None:
    """``--out best.yaml``: the tuned values as ``--set-file`` reads them."""
    body = {p.path: p.text(values[p.path]) for p in params}
    text = "".join(f"# {h}\n" for h in header) + yaml.safe_dump(body, sort_keys=False, allow_unicode=True)
    write_whole(path, text)


def read_set_file(path: str) -> dict[str, str]:
    """``--set-file best.yaml``: a mapping of override paths to values (as --set)."""
    p = Path(path)
    if not p.is_file():
        raise TuneError(f"{path}: no such file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else path
        raise TuneError(f"{where}: not YAML: {getattr(e, 'problem', e)}") from None
    if data is None:
        return {}
    if not isinstance(data, dict) or not all(isinstance(k, str) for k in data):
        raise TuneError(f"{path}:1:1: --set-file expects a mapping of name: value")
    bad = [k for k, v in data.items() if isinstance(v, (dict, list)) or v is None]
    if bad:
        raise TuneError(f"{path}: {bad[0]!r} needs a single value")
    return {k: v if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else str(v)
            for k, v in data.items()}


def _writable(path: str, suffixes: tuple[str, ...], flag: str) -> Path:
    """Checked before any trial runs; nothing is created (the file may never be written)."""
    import os

    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise TuneError(f"{flag} {path}: must end in {' or '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir() or not parent.is_dir() or not os.access(p if p.exists() else parent, os.W_OK):
        raise TuneError(f"{flag} {path}: cannot write there")
    return p


def main(args, overrides: dict[str, str]) -> int:
    """`chamfer tune` after the command line's own checks (the task loads as given)."""
    from .pool import make_pool, sigterm_as_interrupt

    for name, v, low in (("--trials", args.trials, 1), ("--seeds", args.seeds, 1),
                         ("--confirm", args.confirm, 0), ("--jobs", args.jobs, 1)):
        if v < low:
            raise TuneError(f"{name} must be at least {low}, got {v}")
    if not 0.0 < args.min_success <= 1.0:
        raise TuneError(f"--min-success must be in (0, 1], got {args.min_success}")
    task = load_task(args.task, overrides)
    params = read_params(args.task, args.param, overrides)
    out = _writable(args.out, (".yaml", ".yml"), "--out") if args.out else None
    plot = _writable(args.plot, (".png", ".svg", ".pdf"), "--plot") if args.plot else None
    seed = task.scene.seed if args.seed is None else args.seed
    setup = Setup(args.task, params, Objective(args.objective), args.seeds, seed, args.min_success,
                  overrides, args.controller, args.robot, args.max_time, task.max_time)
    study = Study(setup, args.sampler, args.storage, args.study)
    status = 0
    with make_pool(args.jobs, args.ray) as pool, sigterm_as_interrupt():
        try:
            study.run(args.trials, pool)
        except KeyboardInterrupt:
            status = 130
        best = study.best(5)
        print(f"{task.name}: {len(study.completed())} candidates, seeds {seed}..{seed + args.seeds - 1} "
              f"each, objective {setup.objective.text}, success at least {args.min_success:.0%}"
              + (" (interrupted)" if status else "") + "\n")
        lost = [t for t in study.completed() if str(t.user_attrs.get("failure", "")).startswith("error")]
        if lost:   # trials that never ran (a worker died): the candidate was not measured
            print(f"{len(lost)} candidates lost trials to errors, e.g. #{lost[-1].number}: "
                  f"{lost[-1].user_attrs['failure']}\n")
        if not best:
            print("no candidate met the success constraint")
            return status or 1
        print(format_best(params, best, setup.objective.text))
        if plot is not None:
            from .plots import plot_study

            plot_study(study.study, setup.objective.text, plot)
            print(f"\nplot {plot}")
        if status:
            return status
        header = [command_of(args), *replaced_expressions(args.task, params), f"candidate {best[0].number} of {len(study.completed())}, tuning seeds "
                  f"{seed}..{seed + args.seeds - 1}, objective {setup.objective.text} = {best[0].objective:.4g}"]
        good = True
        if args.confirm:
            first = seed + args.seeds
            print(f"\nconfirmation on fresh seeds {first}..{first + args.confirm - 1}:")
            try:
                tuned, own = confirm(setup, best[0], args.confirm, first, pool,
                                     study=study if args.storage else None)
            except KeyboardInterrupt:
                return 130
            print(format_confirmation(tuned, own, args.confirm))
            good = at_least_as_good(tuned, own)
            header.append(f"confirmation seeds {first}..{first + args.confirm - 1}: tuned "
                          f"{round(tuned.stats['success_rate'] * args.confirm)}/{args.confirm} "
                          f"{tuned.objective:.4g}, the task's own "
                          f"{round(own.stats['success_rate'] * args.confirm)}/{args.confirm} {own.objective:.4g}")
        if out is not None:
            if good:
                write_best(out, params, best[0].values, header)
                print(f"\nbest values {out}  (chamfer run|sweep|test {args.task} --set-file {out})")
            else:
                print(f"\nnot written to {out}: the task's own values did as well or better "
                      f"on the confirmation seeds")
    return 0
