"""Tests of the JTC-style trajectory planner (ROS-free): interpolation, semantics, refusals."""

import dataclasses
import math

import numpy as np
import pytest
from tde_fuzzy_controller.core.joint_trajectory import (ErrorCode, JointTrajectory, NS, plan,
                                                        TrajectoryError, TrajectoryLimits,
                                                        TrajectoryPoint)

JOINTS = ('waist', 'shoulder', 'elbow')
LIMITS = TrajectoryLimits(joints=JOINTS, position_lower=(-2.0, -2.0, -2.0),
                          position_upper=(2.0, 2.0, 2.0), max_joint_velocity=(3.0, 3.0, 3.0))
Z = np.zeros(3)
MS = 1_000_000


def _sample(traj, t_ns):
    q, dq, ddq = np.empty(3), np.empty(3), np.empty(3)
    traj.sample(t_ns, q, dq, ddq)
    return q.copy(), dq.copy(), ddq.copy()


def _plan(points, names=JOINTS, start=0, now=5 * NS, q=Z, dq=Z, ddq=Z, limits=LIMITS):
    return plan(names, points, start, now, q, dq, ddq, limits)


def test_quintic_segment_meets_positions_velocities_and_accelerations_at_both_ends():
    q0, v0, a0 = np.array([0.1, 0.2, 0.3]), np.array([0.5, -0.2, 0.0]), np.array([1.0, 0, -1])
    point = TrajectoryPoint(positions=[0.6, -0.1, 0.4], velocities=[0.0, 0.0, 0.0],
                            accelerations=[0.0, 0.0, 0.0], time_from_start_ns=2 * NS)
    traj = _plan([point], now=NS, q=q0, dq=v0, ddq=a0)
    q, dq, ddq = _sample(traj, NS)
    np.testing.assert_allclose(q, q0, atol=1e-15)
    np.testing.assert_allclose(dq, v0, atol=1e-15)
    np.testing.assert_allclose(ddq, a0, atol=1e-15)
    q, dq, ddq = _sample(traj, 3 * NS - 1)        # 1 ns before the end
    np.testing.assert_allclose(q, [0.6, -0.1, 0.4], atol=1e-8)
    np.testing.assert_allclose(dq, 0.0, atol=1e-7)
    np.testing.assert_allclose(ddq, 0.0, atol=1e-6)
    assert _sample(traj, 10 * NS)[0].tolist() == [0.6, -0.1, 0.4]   # holds the last point


def test_cubic_segments_meet_positions_and_velocities():
    points = [TrajectoryPoint([0.2, 0.0, 0.0], NS, velocities=[0.3, 0.0, 0.0]),
              TrajectoryPoint([0.5, 0.0, 0.0], 2 * NS, velocities=[0.0, 0.0, 0.0])]
    traj = _plan(points, now=0)
    q, dq, _ = _sample(traj, NS)
    assert q[0] == pytest.approx(0.2, abs=1e-12) and dq[0] == pytest.approx(0.3, abs=1e-12)
    # Cubic Hermite through (0, 0, v=0) and (1 s, 0.2, v=0.3): q(0.5 s) by hand.
    h, d, dv = 1.0, 0.2, 0.3
    c2, c3 = (3 * d - dv * h) / h ** 2, (-2 * d + dv * h) / h ** 3
    assert _sample(traj, NS // 2)[0][0] == pytest.approx(c2 * 0.25 + c3 * 0.125, abs=1e-12)


def test_positions_alone_give_a_continuous_acceleration_from_the_current_state():
    a0 = np.array([0.4, -0.3, 0.0])
    v0 = np.array([0.1, 0.0, -0.05])
    points = [TrajectoryPoint([0.3, 0.2, -0.1], NS), TrajectoryPoint([0.1, 0.5, 0.2], 3 * NS),
              TrajectoryPoint([0.4, 0.4, 0.0], 4 * NS)]
    traj = _plan(points, now=0, dq=v0, ddq=a0)
    q, dq, ddq = _sample(traj, 0)
    np.testing.assert_allclose(dq, v0, atol=1e-15)
    np.testing.assert_allclose(ddq, a0, atol=1e-15)
    # At every knot the acceleration just before equals the one just after (C2), and the
    # reference passes through the points.
    for t_ns, expected in ((NS, [0.3, 0.2, -0.1]), (3 * NS, [0.1, 0.5, 0.2])):
        before = _sample(traj, t_ns - 1)
        after = _sample(traj, t_ns)
        np.testing.assert_allclose(after[0], expected, atol=1e-12)
        np.testing.assert_allclose(before[2], after[2], atol=1e-6)
        np.testing.assert_allclose(before[1], after[1], atol=1e-8)
    q, dq, ddq = _sample(traj, 4 * NS - 1)
    np.testing.assert_allclose(dq, 0.0, atol=1e-7)
    np.testing.assert_allclose(ddq, 0.0, atol=1e-6)


def test_the_acceleration_has_no_step_anywhere_along_a_positions_only_trajectory():
    points = [TrajectoryPoint([0.5 * math.sin(k), 0.2 * k, -0.1 * k], (k + 1) * NS)
              for k in range(5)]
    traj = _plan(points, now=0, dq=np.array([0.2, 0.0, 0.0]), ddq=np.array([0.5, 0, 0]))
    acc = np.array([_sample(traj, t)[2] for t in range(0, 6 * NS, 2 * MS)])
    steps = np.abs(np.diff(acc, axis=0)).max()
    assert steps < 0.05      # per 2 ms; an acceleration jump would be of order 1 rad/s^2


def test_a_subset_of_joints_in_any_order_the_others_hold_where_they_are_commanded():
    q0 = np.array([0.1, 0.2, 0.3])
    points = [TrajectoryPoint([0.5, -0.4], 2 * NS)]
    traj = _plan(points, names=('elbow', 'waist'), now=0, q=q0)
    q, dq, _ = _sample(traj, 2 * NS)
    np.testing.assert_allclose(q, [-0.4, 0.2, 0.5])
    for t in range(0, 2 * NS, 100 * MS):
        q, dq, ddq = _sample(traj, t)
        assert q[1] == 0.2 and dq[1] == 0.0 and ddq[1] == 0.0


def test_an_empty_trajectory_holds_the_current_desired_position():
    q0 = np.array([0.1, 0.2, 0.3])
    traj = _plan([], now=NS, q=q0, dq=np.array([1.0, 0, 0]))
    q, dq, ddq = _sample(traj, 2 * NS)
    assert q.tolist() == q0.tolist() and not dq.any() and not ddq.any()


def test_a_start_in_the_future_waits_in_the_current_state():
    points = [TrajectoryPoint([0.5, 0.0, 0.0], NS)]
    traj = _plan(points, start=7 * NS, now=5 * NS)
    assert _sample(traj, 6 * NS)[0].tolist() == [0.0, 0.0, 0.0]
    assert _sample(traj, 8 * NS)[0][0] == pytest.approx(0.5)
    assert traj.end_ns == 8 * NS


def test_replacing_a_trajectory_mid_motion_starts_from_its_desired_state():
    first = _plan([TrajectoryPoint([1.0, 0.0, 0.0], 2 * NS)], now=0)
    t = 700 * MS
    state = _sample(first, t)
    second = plan(JOINTS, [TrajectoryPoint([-0.5, 0.0, 0.0], NS)], 0, t, *state, LIMITS)
    after = _sample(second, t)
    for a, b in zip(state, after):
        np.testing.assert_allclose(a, b, atol=1e-15)


def test_times_are_integer_nanoseconds_so_the_epoch_does_not_matter():
    """A trajectory stamped at 1.8e9 s gives the same reference as one stamped at 0."""
    points = [TrajectoryPoint([0.3, -0.2, 0.1], 1_234_567_891),
              TrajectoryPoint([0.0, 0.4, -0.3], 2_500_000_003)]
    epoch = 1_800_000_000 * NS + 123_456_789
    near = _plan(points, start=NS, now=NS)
    far = _plan(points, start=epoch + NS, now=epoch + NS)
    for k in range(0, 1400):
        t = NS + k * 2 * MS + 17
        for a, b in zip(_sample(near, t), _sample(far, epoch + t)):
            assert a.tolist() == b.tolist()


@pytest.mark.parametrize('names, points, start, match', [
    (('waist', 'wrist'), [TrajectoryPoint([0.1, 0.1], NS)], 0, r"unknown joints \['wrist'\]"),
    (('waist', 'waist'), [TrajectoryPoint([0.1, 0.1], NS)], 0, 'duplicate joint names'),
    (JOINTS, [TrajectoryPoint([0.1, 0.1], NS)], 0, r'points\[0\].positions: expected 3'),
    (JOINTS, [TrajectoryPoint([0.1, math.nan, 0.0], NS)], 0, 'must be finite'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS, velocities=[0.0, math.inf, 0.0]),
              TrajectoryPoint([0.2, 0.0, 0.0], 2 * NS, velocities=[0.0] * 3)], 0,
     'must be finite'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], 2 * NS), TrajectoryPoint([0.2, 0, 0], 2 * NS)],
     0, 'time_from_start must increase'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], -NS)], 0, 'time_from_start must increase'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], 1.5)], 0, 'integer ns'),
    (JOINTS, [TrajectoryPoint([0.1, 2.5, 0.0], NS)], 0, r'shoulder = 2.5 rad is outside'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS, velocities=[4.0, 0.0, 0.0]),
              TrajectoryPoint([0.2, 0.0, 0.0], 2 * NS, velocities=[0.0] * 3)], 0,
     'waist velocity 4 rad/s beyond max_joint_velocity 3'),
    (JOINTS, [TrajectoryPoint([1.9, 0.0, 0.0], 100 * MS)], 0,
     'the interpolation needs .* rad/s in segment 0, beyond max_joint_velocity'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS)], 3 * NS, r'start stamp 2.000 s in the past'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS, velocities=[0.1, 0.0, 0.0])], 0,
     'the last point must be at rest'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], 0)], 0, 'must equal the current desired'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS, accelerations=[0.0] * 3)], 0,
     'accelerations given without velocities'),
    (JOINTS, [TrajectoryPoint([0.1, 0.0, 0.0], NS, velocities=[0.0] * 3),
              TrajectoryPoint([0.2, 0.0, 0.0], 2 * NS)], 0, 'the same fields'),
], ids=['unknown', 'duplicate', 'length', 'nan', 'inf-velocity', 'not-increasing',
        'negative-time', 'float-time', 'position-limit', 'velocity-given',
        'velocity-interpolated', 'stale-start', 'last-not-at-rest', 'jump-at-zero',
        'acc-without-vel', 'mixed-fields'])
def test_bad_trajectories_are_refused_as_a_whole_with_a_reason(names, points, start, match):
    with pytest.raises(TrajectoryError, match=match):
        _plan(points, names=names, start=start, now=5 * NS)


def test_a_first_point_at_zero_equal_to_the_current_position_is_accepted():
    q0 = np.array([0.1, 0.0, 0.0])
    traj = _plan([TrajectoryPoint(q0, 0), TrajectoryPoint([0.3, 0.0, 0.0], NS)], now=0, q=q0)
    assert _sample(traj, NS)[0][0] == pytest.approx(0.3)


def test_hold_is_a_trajectory_without_segments():
    traj = JointTrajectory.hold(5, [0.1, 0.2, 0.3])
    assert traj.end_ns == 5 and traj.final_positions.tolist() == [0.1, 0.2, 0.3]


@pytest.mark.parametrize('kwargs, match', [
    ({'position_lower': (3.0, -2.0, -2.0)}, r'position limits\[0\]: lower 3.0 must be < upper'),
    ({'max_joint_velocity': (3.0, 0.0, 3.0)}, r'max_joint_velocity\[1\]'),
    ({'position_upper': (2.0, 2.0)}, 'position_upper: expected 3'),
    ({'max_start_age_ns': 0.5}, 'max_start_age_ns'),
])
def test_limits_are_validated(kwargs, match):
    from dataclasses import replace
    with pytest.raises(ValueError, match=match):
        replace(LIMITS, **kwargs).validate()


def test_a_future_start_lets_the_current_reference_run_until_then():
    moving = _plan([TrajectoryPoint([0.4, 0.0, 0.0], 2 * NS)], now=0)
    # At 0.5 s a trajectory stamped to start at 1.0 s arrives (while the first one moves).
    later = plan(JOINTS, [TrajectoryPoint([-0.2, 0.0, 0.0], NS)], NS, NS // 2, Z, Z, Z,
                 LIMITS, previous=moving)
    a, b = (np.zeros(3) for _ in range(2))
    for t in (NS // 2, 3 * NS // 4, NS - 1):
        moving.sample(t, a, b, b.copy())
        q, dq, ddq = np.zeros(3), np.zeros(3), np.zeros(3)
        later.sample(t, q, dq, ddq)
        np.testing.assert_array_equal(q, a)   # still the first motion
    # From 1.0 s on it leaves from the first motion's state there: continuous, C2.
    state = [np.zeros(3) for _ in range(3)]
    moving.sample(NS, *state)
    new = [np.zeros(3) for _ in range(3)]
    later.sample(NS, *new)
    for x, y in zip(state, new):
        np.testing.assert_allclose(x, y, atol=1e-12)
    assert later.start_ns == NS and later.end_ns == 2 * NS
    later.sample(2 * NS, *new)
    np.testing.assert_allclose(new[0], [-0.2, 0.0, 0.0])


def test_a_past_start_starts_now_and_leaves_out_the_points_already_past():
    points = [TrajectoryPoint([0.1, 0.0, 0.0], NS // 10), TrajectoryPoint([0.3, 0.0, 0.0], NS)]
    # Stamped 0.5 s ago: the first point (at 0.1 s) is past, the second is due in 0.5 s.
    traj = _plan(points, start=5 * NS - NS // 2)
    assert traj.start_ns == 5 * NS and traj.end_ns == 5 * NS + NS // 2
    q, dq, ddq = np.zeros(3), np.zeros(3), np.zeros(3)
    traj.sample(5 * NS, q, dq, ddq)   # from the current state: no jump
    np.testing.assert_array_equal(q, Z)
    traj.sample(traj.end_ns, q, dq, ddq)
    np.testing.assert_allclose(q, [0.3, 0.0, 0.0])
    patient = dataclasses.replace(LIMITS, max_start_age_ns=2 * NS)
    with pytest.raises(TrajectoryError, match='ended 0.300 s ago') as info:
        _plan(points, start=5 * NS - 13 * NS // 10, limits=patient)
    assert info.value.code == ErrorCode.OLD_HEADER_TIMESTAMP


def test_a_long_positions_only_trajectory_is_c2_through_every_point():
    """500 points (the O(m) moment sweep): each point met, acceleration continuous there."""
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.integers(NS // 10, NS // 4, 500))
    targets = np.cumsum(rng.uniform(-0.03, 0.03, (500, 3)), axis=0)   # a slow random walk
    traj = _plan([TrajectoryPoint(list(x), int(t)) for x, t in zip(targets, times)], now=0)
    for i in (0, 137, 498):
        before, after = _sample(traj, int(times[i]) - 1), _sample(traj, int(times[i]))
        np.testing.assert_allclose(after[0], targets[i], atol=1e-12)
        np.testing.assert_allclose(before[2], after[2], atol=1e-5)   # 1 ns apart
    np.testing.assert_allclose(_sample(traj, int(times[-1]))[0], targets[-1], atol=1e-12)


def test_the_sample_on_floats_is_the_numpy_sample_to_the_bit():
    # Up to SCALAR_JOINTS joints sample() works on floats; the numpy expressions are the
    # reference (and the path of more joints).
    rng = np.random.default_rng(7)
    points = [TrajectoryPoint(list(rng.uniform(-0.5, 0.5, 3)), int(t * NS))
              for t in (0.4, 0.9, 1.3, 2.0)]
    traj = _plan(points, now=0, dq=np.array([0.1, -0.2, 0.0]), ddq=np.array([0.3, 0, -1]))
    reference = _plan(points, now=0, dq=np.array([0.1, -0.2, 0.0]),
                      ddq=np.array([0.3, 0, -1]))
    reference._segments_values = None                      # noqa: SLF001
    times = np.concatenate((rng.integers(-NS, 3 * NS, 2000), [0, int(0.4 * NS), 2 * NS]))
    for t in times.tolist():
        for a, b in zip(_sample(traj, t), _sample(reference, t)):
            assert [x.hex() for x in a.tolist()] == [x.hex() for x in b.tolist()]
