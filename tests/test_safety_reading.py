"""The supervisor's check of the raw reading (every channel, before any filter) and the
joint-limit edge cases tests/test_safety.py leaves: no physics."""

import math

import numpy as np
import pytest

from chamfer.safety import Limits, SafetySupervisor

Q = np.zeros(2)
CALM = {"f_norm": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}
CHANNELS = ("fx", "fy", "fz", "tx", "ty", "tz")


def _raw(**values):
    raw = np.zeros(6)
    for k, v in values.items():
        raw[CHANNELS.index(k)] = v
    return raw


@pytest.mark.parametrize("channel", CHANNELS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_raw_channel_faults_at_once_and_is_named(channel, bad):
    """The filtered signals are still calm: the raw reading alone must stop the arm."""
    why = SafetySupervisor().check(CALM, Q, Q, _raw(**{channel: bad}))
    assert why == f"non-finite force/torque reading ({channel} = {bad})"


def test_the_first_non_finite_channel_is_the_one_named():
    why = SafetySupervisor().check(CALM, Q, Q, _raw(fy=1.0, ty=math.nan, tz=math.inf))
    assert why == "non-finite force/torque reading (ty = nan)"


@pytest.mark.parametrize("channel", ["fx", "fy", "fz"])
def test_the_raw_force_limit_on_each_force_channel_alone(channel):
    s = SafetySupervisor(Limits(max_raw_force=400.0))
    assert s.check(CALM, Q, Q, _raw(**{channel: -400.0})) is None          # at the limit
    assert s.check(CALM, Q, Q, _raw(**{channel: 400.5})) == \
        "contact force reading 400.5 N above the raw limit 400 N"
    assert s.check(CALM, Q, Q, _raw(**{channel: -401.0})) is not None


def test_the_raw_force_limit_is_on_the_magnitude_of_the_three_forces():
    s = SafetySupervisor(Limits(max_raw_force=400.0))
    # each below the limit, their magnitude above it: 3 x 240 N -> 415.7 N
    assert s.check(CALM, Q, Q, _raw(fx=240.0, fy=-240.0, fz=240.0)) == \
        "contact force reading 415.7 N above the raw limit 400 N"
    assert s.check(CALM, Q, Q, _raw(fx=230.0, fy=230.0, fz=-230.0)) is None   # 398.4 N
    assert s.check(CALM, Q, Q, _raw(fx=300.0, fy=300.0)) is not None            # 424 N
    assert s.check(CALM, Q, Q, _raw(fy=300.0, fz=300.0)) is not None
    assert s.check(CALM, Q, Q, _raw(fx=300.0, fz=300.0)) is not None


def test_torques_do_not_count_as_force():
    s = SafetySupervisor(Limits(max_raw_force=400.0))
    assert s.check(CALM, Q, Q, _raw(fz=399.0, tx=500.0, ty=500.0, tz=500.0)) is None


def test_a_good_raw_reading_leaves_the_other_checks_to_run():
    s = SafetySupervisor(Limits(max_force=50.0))
    assert s.check(dict(CALM, f_norm=60.0), Q, Q, _raw(fz=10.0)).startswith("contact force 60.0 N")
    assert s.check(dict(CALM, f_norm=60.0), Q, Q, None).startswith("contact force 60.0 N")


def test_a_joint_with_one_infinite_limit_is_not_checked():
    s = SafetySupervisor(Limits(joint_margin=0.01), joint_limits=([-1.0, -np.inf], [1.0, 2.0]))
    assert s.check(CALM, np.array([0.0, -1e9]), Q) is None
    assert s.check(CALM, np.array([0.0, 1e9]), Q) is None
    assert s.check(CALM, np.array([1.5, 0.0]), Q).startswith("joint 1 at")


def test_limits_given_as_lists_of_ints_keep_their_margin():
    s = SafetySupervisor(Limits(joint_margin=0.25), joint_limits=([0, 0], [1, 1]))
    assert s.check(CALM, np.array([0.25, 0.75]), Q) is None
    assert s.check(CALM, np.array([0.24, 0.5]), Q).startswith("joint 1 at")


def test_at_the_margin_exactly_is_within_both_ways():
    s = SafetySupervisor(Limits(joint_margin=0.25), joint_limits=([-2.0], [2.0]))
    one = np.zeros(1)
    assert s.check(CALM, np.array([-1.0]), one) is None
    assert s.check(CALM, np.array([1.0]), one) is None
    assert "at its limit (114.6 deg)" in s.check(CALM, np.array([1.0001]), one)
    assert "at its limit (-114.6 deg)" in s.check(CALM, np.array([-1.0001]), one)


def test_joints_print_in_degrees_unless_said_prismatic():
    s = SafetySupervisor(Limits(joint_margin=0.0), joint_limits=([-1.0], [1.0]))
    assert s.check(CALM, np.array([1.5]), np.zeros(1)).endswith("deg)")


def test_a_non_finite_pose_faults_and_says_so():
    why = SafetySupervisor().check(dict(CALM, y=math.nan), Q, Q, _raw())
    assert why == "non-finite tool pose"


def test_the_workspace_reach_is_printed_in_mm():
    why = SafetySupervisor(Limits(workspace=0.2)).check(dict(CALM, z=0.5), Q, Q)
    assert why == "tool 500 mm from the task frame, beyond the workspace limit"


def test_a_finite_reading_whose_norm_overflows_is_a_force_over_the_limit_not_a_non_finite_one():
    """1e200 N on fx is finite; its norm overflows to inf, past the raw limit: the message
    says so, and names no channel as non-finite."""
    why = SafetySupervisor().check(CALM, Q, Q, _raw(fx=1e200))
    assert why == "contact force reading inf N above the raw limit 400 N"
