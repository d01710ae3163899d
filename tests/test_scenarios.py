"""The scenarios of tasks/ and examples/ run as tests through the pytest plugin
(chamfer/pytest_plugin.py, configured by pyproject's ``chamfer_tasks``): one test per
seed, ids ``tasks/peg_in_hole.yaml::nominal[seed1]``. Here: that there is something to
collect."""

from chamfer.examples import catalogue
from chamfer.testing import cases_of


def test_every_shipped_task_file_has_scenarios():
    shipped = catalogue()
    assert "peg_in_hole" in shipped
    for ex in shipped.values():
        assert cases_of(ex.path), f"{ex.path} has no scenarios"
