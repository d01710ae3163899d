"""Scenarios: the expectations a task file keeps about its own runs.

``run_scenario`` executes one seed of a scenario and returns the list of unmet
expectations (empty when the run is as expected), so ``pytest`` and the CLI share one
meaning of "passes".
"""

from __future__ import annotations

from .run import Run, RunResult


def is_subsequence(wanted: list[str], seen: list[str]) -> bool:
    it = iter(seen)
    return all(any(s == w for s in it) for w in wanted)


def unmet(expect, result: RunResult) -> list[str]:
    problems = []
    if expect.outcome is not None and result.outcome != expect.outcome:
        problems.append(f"outcome {result.outcome} ({result.fault or 'no fault'}), expected {expect.outcome}")
    if expect.time_below is not None and result.sim_time >= expect.time_below:
        problems.append(f"took {result.sim_time:.2f} s, expected below {expect.time_below:g} s")
    if expect.peak_force_below is not None and result.peak_force >= expect.peak_force_below:
        problems.append(f"peak force {result.peak_force:.1f} N, expected below {expect.peak_force_below:g} N")
    if expect.visited and not is_subsequence(expect.visited, result.visited):
        problems.append(f"visited {result.visited}, expected {expect.visited} in that order")
    names = [e["name"] for e in result.events]
    for ev in expect.events or ():
        if ev not in names:
            problems.append(f"event {ev!r} never fired (events: {names})")
    return problems


def run_scenario(task, scenario, seed: int) -> tuple[RunResult, list[str]]:
    result = Run(task, seed=seed, inject=scenario.inject, scene_params=scenario.params).execute()
    return result, unmet(scenario.expect, result)
