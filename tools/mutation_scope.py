"""pytest plugin for mutmut's stats run (tools/mutation.py stages it beside the tests).

mutmut credits a function to the test whose teardown follows the call. A fixture of
module scope is built in the setup of the first test that uses it, so what it calls (a
scene builder, an arm's set-up) is credited to that test alone, and a mutant there runs
against that one test, however many others read what the fixture built. At the end of
the stats run this widens each function's tests to every test of the same files, so a
mutant in what a shared fixture built meets the tests that read it.
"""

from __future__ import annotations

from collections import defaultdict


def pytest_sessionfinish(session, exitstatus):
    from mutmut.state import state

    by_file = defaultdict(set)
    for item in session.items:
        by_file[item.nodeid.split("::")[0]].add(item.nodeid)
    tests = state().tests_by_mangled_function_name
    for function, ids in tests.items():
        files = {t.split("::")[0] for t in ids}
        tests[function] = set(ids).union(*(by_file.get(f, ()) for f in files))
