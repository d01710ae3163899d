"""The safety supervisor's checks one by one, at and just past each limit (no physics)."""

import math

import numpy as np
import pytest

from chamfer.safety import Limits, SafetySupervisor


def _signals(f=0.0, x=0.0, y=0.0, z=0.0):
    return {"f_norm": f, "x": x, "y": y, "z": z}


Q = np.zeros(2)


def test_within_every_limit_is_none():
    assert SafetySupervisor().check(_signals(10.0, 0.1, -0.1, 0.2), Q, Q) is None


@pytest.mark.parametrize("f, q, dq, why", [
    (math.nan, Q, Q, "non-finite force/torque reading"),
    (math.inf, Q, Q, "non-finite force/torque reading"),
    (0.0, np.array([0.0, math.nan]), Q, "non-finite joint state"),
    (0.0, Q, np.array([-math.inf, 0.0]), "non-finite joint state"),
])
def test_a_non_finite_reading_faults(f, q, dq, why):
    assert SafetySupervisor().check(_signals(f), q, dq) == why


@pytest.mark.parametrize("which", ["q", "dq"])
@pytest.mark.parametrize("joint", [0, 1, 2])
def test_a_nan_in_any_joint_faults(which, joint):
    # NaN fails every comparison, so only the finiteness check can see it: each joint's,
    # not just the last one's, must reach it (no limits here to trip instead)
    state = {"q": np.zeros(3), "dq": np.zeros(3)}
    state[which][joint] = math.nan
    assert SafetySupervisor().check(_signals(), state["q"], state["dq"]) == "non-finite joint state"


def test_the_force_limit_is_strict_and_named():
    s = SafetySupervisor(Limits(max_force=50.0))
    assert s.check(_signals(50.0), Q, Q) is None
    assert s.check(_signals(50.1), Q, Q) == "contact force 50.1 N above the limit 50 N"


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_the_workspace_box_on_every_axis(axis):
    s = SafetySupervisor(Limits(workspace=0.2))
    assert s.check(_signals(**{axis: -0.2}), Q, Q) is None
    assert s.check(_signals(**{axis: 0.201}), Q, Q) == \
        "tool 201 mm from the task frame, beyond the workspace limit"
    assert s.check(_signals(**{axis: -0.25}), Q, Q) is not None
    assert s.check(_signals(**{axis: 0.6}), Q, Q) == \
        "tool 600 mm from the task frame, beyond the workspace limit"   # metres to mm, exactly


def test_joint_limits_with_their_margin_names_and_units():
    s = SafetySupervisor(Limits(joint_margin=0.01), joint_limits=([-1.0, -0.2, -np.inf], [1.0, 0.0, np.inf]),
                         joint_names=["j1", "j3", "free"], prismatic=[False, True, False])
    z = np.zeros(3)
    assert s.check(_signals(), np.array([0.979, -0.1, 1e6]), z) is None     # the infinite one unchecked
    assert s.check(_signals(), np.array([0.98, -0.1, 0.0]), z) is None      # at the margin
    why = s.check(_signals(), np.array([0.981, -0.1, 0.0]), z)
    assert why == f"j1 at {math.degrees(0.981):.1f} deg, at its limit ({math.degrees(1.0):.1f} deg)"
    why = s.check(_signals(), np.array([-0.981, -0.1, 0.0]), z)
    assert why == f"j1 at {math.degrees(-0.981):.1f} deg, at its limit ({math.degrees(-1.0):.1f} deg)"
    assert s.check(_signals(), np.array([0.0, -0.1985, 0.0]), z) == "j3 at -198.5 mm, at its limit (-200.0 mm)"
    assert s.check(_signals(), np.array([0.0, -0.0015, 0.0]), z) == "j3 at -1.5 mm, at its limit (0.0 mm)"


@pytest.mark.parametrize("q", [[-1.0, 1.5], [1.0, -1.5]])
def test_the_joint_named_is_the_one_past_its_limit_not_one_at_it(q):
    """A joint exactly at its limit is within it (the check is strict), so the message
    names the joint that is past its own, even after one that is at its limit."""
    s = SafetySupervisor(Limits(joint_margin=0.0), joint_limits=([-1.0, -1.0], [1.0, 1.0]),
                         joint_names=["j1", "j2"])
    assert s.check(_signals(), np.array([q[0], 0.0]), Q) is None
    assert s.check(_signals(), np.array(q), Q).startswith("j2 at")


def test_joints_are_named_by_number_without_names_and_checked_before_the_workspace():
    s = SafetySupervisor(joint_limits=([-1.0, -1.0], [1.0, 1.0]))
    assert s.check(_signals(x=1.0), np.array([0.0, 1.0]), Q).startswith("joint 2 at")
    assert s.check(_signals(300.0), np.array([0.0, 1.0]), Q).startswith("contact force")
    assert SafetySupervisor().check(_signals(x=1.0), np.array([0.0, 100.0]), Q).startswith("tool")


def test_a_joint_speed_above_its_limit_faults_on_that_reading_at_it_not():
    """The robot's published joint speeds: a sensed speed beyond one (either sign) faults
    on the reading it arrives in, named with its joint and unit; one at the limit passes."""
    s = SafetySupervisor(Limits(joint_speed_factor=1.0), joint_limits=([-3.0, -0.2], [3.0, 0.0]), joint_speeds=[1.6, 0.5],
                         joint_names=["joint_1", "j3"], prismatic=[False, True])
    q = np.array([0.0, -0.1])
    assert s.check(_signals(), q, np.array([1.6, -0.5])) is None
    assert s.check(_signals(), q, np.array([-1.6, 0.5])) is None
    assert s.check(_signals(), q, np.array([1.6001, 0.0])) == \
        "joint_1 moving at 1.60 rad/s, above its speed limit 1.60 rad/s"
    assert s.check(_signals(), q, np.array([-7.3, 0.0])) == \
        "joint_1 moving at 7.30 rad/s, above its speed limit 1.60 rad/s"
    assert s.check(_signals(), q, np.array([0.0, -0.51])) == \
        "j3 moving at 0.51 m/s, above its speed limit 0.50 m/s"
    assert SafetySupervisor(joint_speeds=[1.0, 1.0]).check(_signals(), Q, np.array([0.0, 3.5])) is None
    assert SafetySupervisor(joint_speeds=[1.0, 1.0]).check(_signals(), Q, np.array([0.0, 3.51])) == \
        "joint 2 moving at 3.51 rad/s, above its speed limit 3.50 rad/s"  # the default 3.5x
    assert SafetySupervisor().check(_signals(), Q, np.array([0.0, 100.0])) is None  # none declared


@pytest.mark.parametrize("case", [
    {}, {"raw": [0.0, 0.0, math.nan, 0.0, 0.0, 0.0]}, {"raw": [0.0, 0.0, 450.0, 0.0, 0.0, 0.0]},
    {"f": math.nan}, {"f": 250.0}, {"q": [0.0, math.nan]}, {"dq": [0.0, math.nan]},
    {"q": [0.0, 1.0]}, {"dq": [0.0, -3.0]}, {"dq": [2.0, 0.0]}, {"x": math.nan}, {"y": 0.3},
])
def test_the_array_branch_finds_what_the_list_branch_finds(case):
    """``check`` hands the robot's float64 arrays to the compiled kernel and lists to its
    Python form; the mutation run (``CHAMFER_JIT=0``) takes only the list branch, so the
    array branch runs here by Python (``limits_broken`` reads both) on every limit in turn."""
    from chamfer.safety import limits_broken

    def made(compiled):
        s = SafetySupervisor(joint_limits=([-1.0, -1.0], [1.0, 1.0]), joint_speeds=[0.5, 0.5])
        s._broken, s._compiled = limits_broken, compiled
        return s

    q, dq = np.array(case.get("q", [0.0, 0.0])), np.array(case.get("dq", [0.0, 0.0]))
    raw = np.array(case.get("raw", [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    sig = _signals(case.get("f", 1.0), case.get("x", 0.0), case.get("y", 0.0))
    lists = made(False).check(sig, q, dq, raw)
    assert made(True).check(sig, q, dq, raw) == lists
    assert made(True).check(sig, q, dq) == made(False).check(sig, q, dq)
    assert (lists is None) == (case == {})
