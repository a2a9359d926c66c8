"""Unit tests of the goal tolerances and the goal monitor (core/trajectory_goal.py)."""

import numpy as np
import pytest

from tde_fuzzy_controller.core.joint_trajectory import (ErrorCode, plan, TrajectoryError,
                                                        TrajectoryLimits, TrajectoryPoint)
from tde_fuzzy_controller.core.trajectory_goal import (GoalMonitor, JointToleranceSpec,
                                                       resolve_tolerances, ToleranceDefaults)

JOINTS = ('a', 'b', 'c')
NS = 10**9
LIMITS = TrajectoryLimits(JOINTS, (-3.0,) * 3, (3.0,) * 3, (6.0,) * 3)
ZERO = np.zeros(3)


def _defaults(path=(0.0, 0.0, 0.0), goal=(0.0, 0.0, 0.0), stopped=0.01, goal_time_ns=0):
    return ToleranceDefaults(JOINTS, path, goal, stopped, goal_time_ns)


def test_zero_defaults_check_nothing_but_the_stopped_velocity():
    tol = resolve_tolerances(_defaults(), [], [], 0)
    assert np.isinf(tol.path_position).all() and np.isinf(tol.path_velocity).all()
    assert np.isinf(tol.goal_position).all()
    np.testing.assert_array_equal(tol.goal_velocity, [0.01] * 3)
    assert tol.goal_time_ns == 0


def test_goal_entries_override_erase_or_keep_the_defaults():
    tol = resolve_tolerances(
        _defaults(path=(0.1, 0.2, 0.3), goal=(0.01, 0.02, 0.03), goal_time_ns=NS),
        [JointToleranceSpec('b', position=-1.0, velocity=0.5)],
        [JointToleranceSpec('c', position=0.005), JointToleranceSpec('a', velocity=-1.0)],
        250_000_000)
    np.testing.assert_array_equal(tol.path_position, [0.1, np.inf, 0.3])
    np.testing.assert_array_equal(tol.path_velocity, [np.inf, 0.5, np.inf])
    np.testing.assert_array_equal(tol.goal_position, [0.01, 0.02, 0.005])
    np.testing.assert_array_equal(tol.goal_velocity, [np.inf, 0.01, 0.01])
    assert tol.goal_time_ns == 250_000_000
    assert resolve_tolerances(_defaults(goal_time_ns=NS), [], [], 0).goal_time_ns == NS


@pytest.mark.parametrize('path, goal, goal_time, code, match', [
    ([JointToleranceSpec('z', 0.1)], [], 0, ErrorCode.INVALID_JOINTS, "unknown joint 'z'"),
    ([], [JointToleranceSpec('a', -0.5)], 0, ErrorCode.INVALID_GOAL, r'goal_tolerance\[0\]'),
    ([JointToleranceSpec('a', float('nan'))], [], 0, ErrorCode.INVALID_GOAL, 'nan'),
    ([], [JointToleranceSpec('a', acceleration=-3.0)], 0, ErrorCode.INVALID_GOAL,
     'acceleration'),
    ([], [], -1, ErrorCode.INVALID_GOAL, 'goal_time_tolerance'),
])
def test_bad_tolerances_are_refused_with_their_code(path, goal, goal_time, code, match):
    with pytest.raises(TrajectoryError, match=match) as info:
        resolve_tolerances(_defaults(), path, goal, goal_time)
    assert info.value.code == code


def test_defaults_are_validated():
    with pytest.raises(ValueError, match='path_position'):
        _defaults(path=(0.1, -0.1, 0.0)).validate()
    with pytest.raises(ValueError, match='goal_time_ns'):
        _defaults(goal_time_ns=-1).validate()
    _defaults().validate()


def test_planner_refusals_carry_the_action_codes():
    q = [0.0, 0.0, 0.0]
    point = [TrajectoryPoint([0.1], NS)]
    for names, start, code in ((['z'], 0, ErrorCode.INVALID_JOINTS),
                               (['a', 'a'], 0, ErrorCode.INVALID_JOINTS),
                               (['a'], 1, ErrorCode.OLD_HEADER_TIMESTAMP)):
        with pytest.raises(TrajectoryError) as info:
            plan(names, point, start, 5 * NS, q, q, q, LIMITS)
        assert info.value.code == code
    with pytest.raises(TrajectoryError) as info:
        plan(['a'], [TrajectoryPoint([9.0], NS)], 0, 0, q, q, q, LIMITS)
    assert info.value.code == ErrorCode.INVALID_GOAL


def _monitor(tol_defaults, path=(), goal=(), goal_time_ns=0):
    trajectory = plan(JOINTS, [TrajectoryPoint([0.2, 0.0, -0.1], NS)], 0, 0, ZERO, ZERO, ZERO,
                      LIMITS)
    return GoalMonitor(trajectory, resolve_tolerances(tol_defaults, path, goal, goal_time_ns),
                       JOINTS), trajectory


def test_path_tolerance_is_checked_before_the_end_only():
    monitor, _ = _monitor(_defaults(path=(0.01, 0.01, 0.01)))
    assert monitor.check(NS // 2, ZERO, np.array([0.0, 0.009, 0.0]), ZERO) is None
    out = monitor.check(NS // 2, ZERO, np.array([0.0, -0.02, 0.0]), ZERO)
    assert not out.succeeded and out.code == ErrorCode.PATH_TOLERANCE_VIOLATED
    assert out.text == 'b position error -0.02 rad outside its path tolerance 0.01 rad'
    # At and after the end the goal tolerance applies instead (here: unchecked, success).
    final = np.array([0.2, 0.0, -0.1])
    assert monitor.check(NS, final + 0.05, ZERO, ZERO).succeeded


def test_path_velocity_tolerance_aborts_too():
    monitor, _ = _monitor(_defaults(), path=[JointToleranceSpec('c', velocity=0.1)])
    out = monitor.check(NS // 2, ZERO, ZERO, np.array([0.0, 0.0, 0.2]))
    assert out.code == ErrorCode.PATH_TOLERANCE_VIOLATED and 'c velocity error' in out.text


def test_goal_succeeds_inside_its_tolerance_and_slow_enough():
    monitor, _ = _monitor(_defaults(goal=(1e-3, 1e-3, 1e-3)))
    final = np.array([0.2, 0.0, -0.1])
    assert monitor.check(NS, final + 2e-3, ZERO, ZERO) is None       # outside: waits
    assert monitor.check(NS + 1, final, ZERO, np.array([0.0, 0.02, 0.0])) is None  # moving
    out = monitor.check(NS + 2, final + 5e-4, ZERO, np.array([0.0, 0.005, 0.0]))
    assert out.succeeded and out.code == ErrorCode.SUCCESSFUL and out.text == ''


def test_goal_time_bounds_the_wait_and_zero_waits_for_ever():
    final = np.array([0.2, 0.0, -0.1])
    forever, _ = _monitor(_defaults(goal=(1e-3,) * 3))
    assert forever.check(NS + 100 * NS, final + 0.1, ZERO, ZERO) is None
    bounded, _ = _monitor(_defaults(goal=(1e-3,) * 3), goal_time_ns=NS // 10)
    assert bounded.check(NS + NS // 10, final + 0.1, ZERO, ZERO) is None   # not yet late
    out = bounded.check(NS + NS // 10 + 1, final + np.array([0.0, 0.0, 0.1]), ZERO, ZERO)
    assert not out.succeeded and out.code == ErrorCode.GOAL_TOLERANCE_VIOLATED
    assert out.text.startswith('c position error -0.1 rad outside its goal tolerance 0.001')
    assert 'goal_time_tolerance 0.1 s' in out.text
