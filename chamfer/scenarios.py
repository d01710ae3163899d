"""Scenarios: the expectations a task file keeps about its own runs.

``run_scenario`` executes one seed of a scenario and returns the list of unmet
expectations (empty when the run is as expected), so ``pytest`` and the CLI share one
meaning of "passes".

The audit (``audit``, ``audit_problems``) is the test harness's, never the program's: after
a run it reads the fixture's ground truth in the final MuJoCo state (what the scene
builder declares "assembled" to mean) and calls an ``accept`` that is not a true assembly
a false accept, and a ``fault`` that is one a hidden success.
"""

from __future__ import annotations

from .run import Run, RunResult


def _matches(wanted: str, seen: str) -> bool:
    """A visited entry names a state by its path (``search.spiral``) or its own name."""
    return seen == wanted or seen.endswith("." + wanted)


def is_subsequence(wanted: list[str], seen: list[str]) -> bool:
    it = iter(seen)
    return all(any(_matches(w, s) for s in it) for w in wanted)


def is_path(wanted: list[str], seen: list[str]) -> bool:
    """``seen`` is exactly ``wanted``: every state, in order, and nothing else."""
    return len(wanted) == len(seen) and all(_matches(w, s) for w, s in zip(wanted, seen))


def unmet(expect, result: RunResult) -> list[str]:
    problems = []
    if expect.outcome is not None and result.outcome != expect.outcome:
        problems.append(f"outcome {result.outcome} ({result.fault or 'no fault'}), expected {expect.outcome}")
    if expect.time_below is not None and result.sim_time >= expect.time_below:
        problems.append(f"took {result.sim_time:.2f} s, expected below {expect.time_below:g} s")
    if expect.peak_force_below is not None and result.peak_force >= expect.peak_force_below:
        problems.append(f"peak force {result.peak_force:.1f} N, expected below {expect.peak_force_below:g} N")
    if expect.exact:
        if not is_path(expect.visited, result.visited):
            problems.append(f"visited {result.visited}, expected exactly {expect.visited}")
    elif expect.visited and not is_subsequence(expect.visited, result.visited):
        problems.append(f"visited {result.visited}, expected {expect.visited} in that order")
    path = expect.paths.get(getattr(result, "seed", None))
    if path is not None and not is_path(path, result.visited):
        problems.append(f"visited {result.visited}, expected exactly seed {result.seed}'s path {path}")
    names = [e["name"] for e in result.events]
    for ev in expect.events or ():
        if ev not in names:
            problems.append(f"event {ev!r} never fired (events: {names})")
    return problems


def audit(run: Run) -> tuple[bool, str] | None:
    """(assembled, why) from the fixture's ground truth in the run's final state, or None
    where the fixture declares no such truth."""
    # the robot's own scene: an arm that rebuilds the scene around itself (the Kinova)
    # runs in that one (same fixture, seed and truth)
    scene = getattr(run.robot, "scene", None) or run.scene
    check = getattr(scene, "assembled", None)
    if check is None:
        return None
    robot = run.robot
    ok, why = check(robot.mj_model, robot.mj_data)
    return bool(ok), why


def audit_problems(outcome: str, verdict: tuple[bool, str] | None) -> list[str]:
    """What the truth says against the run's outcome: an accept must be a true assembly,
    a fault must not be one."""
    if verdict is None:
        return []
    assembled, why = verdict
    if outcome == "accept" and not assembled:
        return [f"false accept: the truth says not assembled ({why})"]
    if outcome == "fault" and assembled:
        return [f"hidden success: faulted, but the truth says assembled ({why})"]
    return []


def audit_fields(run: Run, outcome: str) -> dict:
    """The audit of one finished run as fields of a sweep's trial: ``assembled`` (True,
    False, or None where the fixture declares no test) and ``audit`` (the problem, or "")."""
    verdict = audit(run)
    problems = audit_problems(outcome, verdict)
    return {"assembled": None if verdict is None else verdict[0],
            "audit": problems[0] if problems else ""}


def audit_counts(trials: list[dict]) -> dict:
    """A summary's audit over trials carrying ``audit_fields``: accepts the truth says are
    not assembled, faults it says are."""
    return {"false_accepts": sum(1 for r in trials if r.get("outcome") == "accept" and r.get("assembled") is False),
            "hidden_successes": sum(1 for r in trials if r.get("outcome") == "fault" and r.get("assembled") is True)}


def run_scenario(task, scenario, seed: int, robot: str | None = None) -> tuple[RunResult, list[str]]:
    """Run one seed of one of a task file's scenarios (``task.scenarios``) and judge it.

    Parameters:
        task: a ``Task`` from ``load_task``.
        scenario: one of ``task.scenarios`` (its ``params`` and ``inject`` are applied).
        seed: one of its seeds (``scenario.seeds``).
        robot: run on this robot instead of the file's (its per-robot expectations apply).

    Returns:
        ``(result, unmet)``: the ``RunResult`` and, as one line each, every expectation
        it did not meet (empty when it passed), an accept that is not an assembly or a
        fault that is one included.

    Example::

        task = load_task("first_task.yaml")
        for sc in task.scenarios:
            for seed in sc.seeds:
                result, unmet = run_scenario(task, sc, seed)
                print(sc.name, seed, result.outcome, unmet or "ok")
    """
    from .scenes.display import without_meshes

    with without_meshes():   # judged, never drawn: no display meshes (the same physics)
        run = Run(task, seed=seed, inject=scenario.inject, scene_params=scenario.params, robot=robot)
    result = run.execute()
    return result, unmet(scenario.expect.on(run.robot_name), result) + audit_problems(result.outcome, audit(run))
