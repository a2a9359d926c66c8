"""
Joint trajectories with ros2_control's joint_trajectory_controller (JTC) semantics, ROS-free.

A trajectory arrives as joint names and waypoints (positions, optional velocities and
accelerations, ``time_from_start``), with a start time; times are integer nanoseconds
throughout (:mod:`.stamps`), because a real robot stamps its joint states with wall-clock
time (~1.8e9 s), where a float second resolves only ~2.4e-7 s. :func:`plan` checks it as a
whole and turns it into a :class:`JointTrajectory` that the control step samples into
caller-owned arrays.

Semantics (as JTC):

- joints are matched by name, in any order; a subset is allowed, the other joints hold the
  position they are commanded at when the trajectory is accepted;
- interpolation always starts from the *current desired state* (position, velocity and
  acceleration of the reference at the start time), never from the measured one, so that a
  replacement mid-motion is bumpless;
- the start: a zero stamp is now; a stamp in the future lets the reference being followed
  run until then, and the motion leaves from its state at that time; a stamp in the past
  (at most ``max_start_age``) starts the motion now, each point at its own time, the
  points already past left out (all past: refused);
- after the last point the reference holds that point (velocity and acceleration zero, as
  the last point must say, see below);
- an empty trajectory (no points) means: stop and hold (:meth:`JointTrajectory.hold`).

Interpolation per segment, by what the points carry:

- positions, velocities and accelerations: quintic Hermite (p, v, a matched at both ends);
- positions and velocities: cubic Hermite (p, v matched; the acceleration jumps at the
  points, as in JTC);
- positions alone: the point velocities and accelerations come from the C2 cubic spline
  through the points (clamped: it leaves with the current desired velocity and arrives at
  rest), and each segment is the quintic Hermite through those values. The desired
  acceleration is therefore continuous everywhere, also at the start (the first segment
  leaves with the current desired acceleration): the TDE law injects M-bar times it, so a
  jump would be a torque step.

Refused as a whole, with a reason (:class:`TrajectoryError`): unknown or duplicate joint
names, array lengths that do not match the names, non-finite values, ``time_from_start``
not increasing (the first may be 0 only if it equals the current position), positions
outside the joint limits, a velocity (given, or of the interpolation) beyond
``max_joint_velocity``, a start stamp older than ``max_start_age``, and a last point that
is not at rest when it gives velocities or accelerations.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.checks import check_joints, check_vector
from tde_fuzzy_controller.core.signals import SCALAR_JOINTS
from tde_fuzzy_controller.core.stamps import NS

__all__ = ['ErrorCode', 'JointTrajectory', 'TrajectoryError', 'TrajectoryLimits',
           'TrajectoryPoint', 'plan']


class ErrorCode:
    """The result codes of control_msgs/action/FollowJointTrajectory (and of tde_msgs')."""

    SUCCESSFUL = 0
    INVALID_GOAL = -1
    INVALID_JOINTS = -2
    OLD_HEADER_TIMESTAMP = -3
    PATH_TOLERANCE_VIOLATED = -4
    GOAL_TOLERANCE_VIOLATED = -5


class TrajectoryError(ValueError):
    """
    A trajectory refused as a whole; ``str(error)`` is the reason.

    ``code`` is the :class:`ErrorCode` an action goal refused for it ends with:
    INVALID_JOINTS for its joint names, OLD_HEADER_TIMESTAMP for a stale start,
    INVALID_GOAL otherwise.
    """

    def __init__(self, reason: str, code: int = ErrorCode.INVALID_GOAL):
        super().__init__(reason)
        self.code = code


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint, in the order of the trajectory's joint names (rad, rad/s, rad/s^2)."""

    positions: Sequence[float]
    time_from_start_ns: int
    velocities: Sequence[float] = ()
    accelerations: Sequence[float] = ()


@dataclass(frozen=True)
class TrajectoryLimits:
    """
    What a trajectory must respect, per controller joint.

    Attributes
    ----------
    joints : tuple of str
        The controller's joint names (the order of every per-joint array).
    position_lower, position_upper : tuple of float
        Joint limits, rad (-inf/inf: none).
    max_joint_velocity : tuple of float
        Fastest allowed speed, rad/s, of a given velocity and of the interpolation.
    max_start_age_ns : int
        A start stamp older than this (ns before now) is refused.

    """

    joints: tuple[str, ...]
    position_lower: tuple[float, ...]
    position_upper: tuple[float, ...]
    max_joint_velocity: tuple[float, ...]
    max_start_age_ns: int = NS

    def validate(self) -> None:
        """Raise ValueError naming the first invalid field."""
        n = check_joints(self.joints)
        for name in ('position_lower', 'position_upper'):
            values = getattr(self, name)
            if len(values) != n or any(math.isnan(v) for v in values):
                raise ValueError(f'{name}: expected {n} numbers (one per joint)')
        for i, (lo, hi) in enumerate(zip(self.position_lower, self.position_upper)):
            if not lo < hi:
                raise ValueError(f'position limits[{i}]: lower {lo} must be < upper {hi}')
        check_vector('max_joint_velocity', self.max_joint_velocity, n, strict=True)
        if not isinstance(self.max_start_age_ns, int) or self.max_start_age_ns < 0:
            raise ValueError(f'max_start_age_ns = {self.max_start_age_ns!r}: must be an '
                             'integer >= 0')


def _quintic_coefficients(h, p0, v0, a0, p1, v1, a1) -> np.ndarray:
    """
    Return (6, m, n) coefficients c_k of p(tau) = sum c_k tau^k, tau in [0, h] s.

    Every segment at once: ``h`` is (m, 1) s, the end states (m, n).
    """
    c0, c1, c2 = p0, v0, 0.5 * a0
    d = p1 - (c0 + c1 * h + c2 * h * h)
    dv = v1 - (c1 + 2.0 * c2 * h)
    da = a1 - 2.0 * c2
    h2, h3 = h * h, h * h * h
    c3 = (10.0 * d - 4.0 * dv * h + 0.5 * da * h2) / h3
    c4 = (-15.0 * d + 7.0 * dv * h - da * h2) / (h3 * h)
    c5 = (6.0 * d - 3.0 * dv * h + 0.5 * da * h2) / (h3 * h2)
    return np.array([c0, c1, c2, c3, c4, c5])


def _cubic_coefficients(h, p0, v0, p1, v1) -> np.ndarray:
    """Return cubic Hermite segments as (6, m, n) quintic coefficients (c4 = c5 = 0)."""
    d = p1 - p0 - v0 * h
    dv = v1 - v0
    c2 = (3.0 * d - dv * h) / (h * h)
    c3 = (-2.0 * d + dv * h) / (h * h * h)
    zero = np.zeros_like(p0)
    return np.array([p0, v0, c2, c3, zero, zero])


def _spline_knots(times: np.ndarray, positions: np.ndarray, v_start: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the velocities and accelerations at ``times`` of the clamped C2 cubic spline.

    ``positions`` is (m + 1, n) at ``times`` (s, from 0); the spline starts with ``v_start``
    and ends at rest. Solved per joint from the tridiagonal system of the second
    derivatives (the classic moment equations).
    """
    h = np.diff(times)
    m = len(h)
    slopes = np.diff(positions, axis=0) / h[:, None]
    # Moments M_i (accelerations), rows: the clamped start, interior continuity, the clamped
    # end. Diagonally dominant, so the O(m) sweep without pivoting is stable (a dense solve
    # was O(m^3): 78 ms for 1000 points, on the control thread).
    lower = np.concatenate(([0.0], h))                    # lower[i]: row i's left neighbour
    diag = np.empty(m + 1)
    diag[0], diag[m] = 2.0 * h[0], 2.0 * h[m - 1]
    diag[1:m] = 2.0 * (h[:-1] + h[1:])
    upper = np.concatenate((h, [0.0]))                    # upper[i]: row i's right neighbour
    rhs = np.empty((m + 1, positions.shape[1]))
    rhs[0] = 6.0 * (slopes[0] - v_start)
    rhs[1:m] = 6.0 * (slopes[1:] - slopes[:-1])
    rhs[m] = 6.0 * (0.0 - slopes[m - 1])
    moments = _tridiagonal(lower, diag, upper, rhs)
    vel = np.empty_like(positions)
    vel[:-1] = slopes - h[:, None] * (2.0 * moments[:-1] + moments[1:]) / 6.0
    vel[-1] = slopes[-1] + h[-1] * (moments[-2] + 2.0 * moments[-1]) / 6.0
    return vel, moments


def _tridiagonal(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray,
                 rhs: np.ndarray) -> np.ndarray:
    """Solve the tridiagonal system (Thomas' sweep) for every column of ``rhs``."""
    n = len(diag)
    c = np.empty(n)
    d = np.empty_like(rhs)
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n):
        w = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / w
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / w
    for i in range(n - 2, -1, -1):
        d[i] -= c[i] * d[i + 1]
    return d


def _velocity(c: np.ndarray, tau):
    """Return the derivative of the quintic with coefficients ``c`` at ``tau`` (s)."""
    return c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])))


class JointTrajectory:
    """
    A planned reference for every controller joint: piecewise quintic in time.

    Sampled with :meth:`sample` at integer-ns times; before the start it is ``before`` (the
    reference it replaces, which runs until then) or, without one, the state it started from;
    after the end it holds the last point.
    """

    def __init__(self, start_ns: int, knots_ns: np.ndarray, coefficients: np.ndarray,
                 final: np.ndarray, before: 'JointTrajectory | None' = None):
        self.start_ns = int(start_ns)
        # (m + 1,) ns from start_ns, knots_ns[0] = 0, as ints (sample() bisects them)
        self._knots = [int(x) for x in knots_ns.tolist()]
        self._coefficients = coefficients    # (m, 6, n)
        self._final = final                  # (n,) the held last position
        # For up to SCALAR_JOINTS joints, what sample() reads: the coefficients per segment
        # and joint as floats, (m, n, 6).
        self._segments = len(coefficients)
        self._segments_values = coefficients.transpose(0, 2, 1).tolist() if \
            final.size <= SCALAR_JOINTS else None
        self._before = before
        self.end_ns = self.start_ns + int(knots_ns[-1])

    @classmethod
    def hold(cls, start_ns: int, q: Sequence[float],
             before: 'JointTrajectory | None' = None) -> 'JointTrajectory':
        """Return the reference that holds ``q`` (rad) from ``start_ns`` on."""
        q = np.array(q, dtype=float)
        return cls(start_ns, np.zeros(1, dtype=np.int64), np.zeros((0, 6, q.size)), q, before)

    @property
    def final_positions(self) -> np.ndarray:
        """Return the position held after the end, rad (a copy)."""
        return self._final.copy()

    def sample(self, t_ns: int, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> None:
        """Write the reference at ``t_ns`` (absolute, ns) into ``q``, ``dq``, ``ddq``."""
        rel = int(t_ns) - self.start_ns
        if self._before is not None:
            if rel < 0:
                self._before.sample(t_ns, q, dq, ddq)
                return
            self._before = None   # started: the replaced reference is no longer needed
        knots = self._knots
        if not self._segments or rel >= knots[-1]:
            q[:] = self._final
            dq.fill(0.0)   # fill: a tenth of the cost of dq[:] = 0.0 (measured)
            ddq.fill(0.0)
            return
        if rel <= 0:
            k, rel = 0, 0
        else:
            k = bisect.bisect_right(knots, rel) - 1   # np.searchsorted(side='right')
        # The offset inside the segment stays an exact integer until here.
        tau = (rel - knots[k]) * 1e-9
        if self._segments_values is None:
            c = self._coefficients[k]
            q[:] = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
            dq[:] = _velocity(c, tau)
            ddq[:] = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]))
            return
        # Up to SCALAR_JOINTS joints: the same operations per joint, on floats.
        p, v, a = [], [], []
        for c0, c1, c2, c3, c4, c5 in self._segments_values[k]:
            p.append(c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5)))))
            inner = 4.0 * c4 + tau * 5.0 * c5
            v.append(c1 + tau * (2.0 * c2 + tau * (3.0 * c3 + tau * inner)))
            a.append(2.0 * c2 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5)))
        q[:] = p
        dq[:] = v
        ddq[:] = a


def _finite(label: str, values, n: int) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f'{label}: expected numbers, got {values!r}') from None
    if array.shape != (n,):
        raise TrajectoryError(f'{label}: expected {n} values (one per named joint), '
                              f'got {array.size}')
    if not np.isfinite(array).all():
        raise TrajectoryError(f'{label}: values must be finite, got {array.tolist()}')
    return array


def plan(joint_names: Sequence[str], points: Sequence[TrajectoryPoint], start_ns: int,
         now_ns: int, q_d: Sequence[float], dq_d: Sequence[float], ddq_d: Sequence[float],
         limits: TrajectoryLimits, previous: JointTrajectory | None = None) -> JointTrajectory:
    """
    Check a trajectory as a whole and return the reference that follows it.

    Parameters
    ----------
    joint_names : sequence of str
        Names of the trajectory's columns: any order, any subset of ``limits.joints``.
    points : sequence of TrajectoryPoint
        The waypoints; empty: hold the current desired position from ``start_ns``.
    start_ns : int
        When ``time_from_start`` counts from, ns (``0``: now, as JTC's zero stamp). Later than
        now: ``previous`` runs until then and the motion starts from its state there. Earlier
        (at most ``limits.max_start_age_ns``): the motion starts now, from the current state,
        each point at its own time; points already past are left out.
    now_ns : int
        The current time, ns (the time of the sample the trajectory is accepted at).
    q_d, dq_d, ddq_d : sequence of float
        The current desired state of every controller joint: where the interpolation starts.
    limits : TrajectoryLimits
        Joint limits, velocity bound and the oldest accepted start.
    previous : JointTrajectory, optional
        The reference being followed, for a start in the future (without it such a motion
        starts now from the current state, its points at their own times).

    Raises
    ------
    TrajectoryError
        With the reason; nothing else is changed (the caller's motion goes on).

    """
    q_d = np.array(q_d, dtype=float)
    dq_d = np.array(dq_d, dtype=float)
    ddq_d = np.array(ddq_d, dtype=float)
    start_ns = int(now_ns) if int(start_ns) == 0 else int(start_ns)
    if now_ns - start_ns > limits.max_start_age_ns:
        raise TrajectoryError(f'start stamp {(now_ns - start_ns) / NS:.3f} s in the past '
                              f'(at most {limits.max_start_age_ns / NS:g} s)',
                              ErrorCode.OLD_HEADER_TIMESTAMP)
    origin, before = int(now_ns), None
    if start_ns > now_ns:
        if previous is None and not dq_d.any() and not ddq_d.any():
            previous = JointTrajectory.hold(now_ns, q_d)   # at rest: wait there
        if previous is not None:
            # The current reference runs until the start; the motion leaves from its state
            # then. (Moving, without it: the motion starts now, its points at their times.)
            origin, before = start_ns, previous
            previous.sample(start_ns, q_d, dq_d, ddq_d)
    names = list(joint_names)
    if len(set(names)) != len(names):
        raise TrajectoryError(f'duplicate joint names in {names}', ErrorCode.INVALID_JOINTS)
    unknown = [j for j in names if j not in limits.joints]
    if unknown:
        raise TrajectoryError(f'unknown joints {unknown}; the controller has '
                              f'{list(limits.joints)}', ErrorCode.INVALID_JOINTS)
    if not points:
        return JointTrajectory.hold(origin, q_d, before)
    if not names:
        raise TrajectoryError('points without joint names', ErrorCode.INVALID_JOINTS)
    cols = np.array([limits.joints.index(j) for j in names])
    m = len(points)
    k_cols = len(cols)
    positions = np.empty((m, k_cols))
    has_v = [len(p.velocities) > 0 for p in points]
    has_a = [len(p.accelerations) > 0 for p in points]
    if any(has_a) and not all(has_v):
        raise TrajectoryError('accelerations given without velocities')
    if len(set(has_v)) > 1 or len(set(has_a)) > 1:
        raise TrajectoryError('every point must give the same fields (velocities, '
                              'accelerations)')
    velocities = np.zeros((m, k_cols))
    accelerations = np.zeros((m, k_cols))
    times = np.empty(m + 1, dtype=np.int64)
    times[0] = 0
    for i, p in enumerate(points):
        positions[i] = _finite(f'points[{i}].positions', p.positions, k_cols)
        if has_v[i]:
            velocities[i] = _finite(f'points[{i}].velocities', p.velocities, k_cols)
        if has_a[i]:
            accelerations[i] = _finite(f'points[{i}].accelerations', p.accelerations, k_cols)
        t = p.time_from_start_ns
        if isinstance(t, bool) or not isinstance(t, (int, np.integer)):
            raise TrajectoryError(f'points[{i}].time_from_start: expected integer ns')
        times[i + 1] = t
    lower = np.array(limits.position_lower)[cols]
    upper = np.array(limits.position_upper)[cols]
    outside = np.argwhere((positions < lower) | (positions > upper))
    if outside.size:
        i, j = outside[0]
        raise TrajectoryError(f'points[{i}]: {names[j]} = {positions[i, j]:.6g} rad is '
                              f'outside its limits [{lower[j]:.6g}, {upper[j]:.6g}]')
    vmax = np.array(limits.max_joint_velocity)[cols]
    fast = np.argwhere(np.abs(velocities) > vmax)
    if fast.size:
        i, j = fast[0]
        raise TrajectoryError(f'points[{i}]: {names[j]} velocity {velocities[i, j]:.6g} '
                              f'rad/s beyond max_joint_velocity {vmax[j]:.6g}')
    if has_v[-1] and (np.any(velocities[-1] != 0.0) or np.any(accelerations[-1] != 0.0)):
        raise TrajectoryError('the last point must be at rest (velocities and accelerations '
                              '0): the reference holds it')
    if times[1] < 0 or np.any(np.diff(times[1:]) <= 0):
        bad = int(np.argmax(np.diff(times[1:]) <= 0)) + 1 if times[1] >= 0 else 0
        raise TrajectoryError(f'time_from_start must increase: points[{bad}] is not after '
                              'the one before (or is negative)')
    # Point times from the origin of the motion; a start in the past leaves points out.
    times[1:] += start_ns - origin
    past = int(np.count_nonzero(times[1:] < 0))
    if past == m:
        raise TrajectoryError(f'the trajectory ended {-times[-1] / NS:.3f} s ago (start stamp '
                              f'{(now_ns - start_ns) / NS:.3f} s in the past)',
                              ErrorCode.OLD_HEADER_TIMESTAMP)
    if past:
        positions, velocities, accelerations = \
            positions[past:], velocities[past:], accelerations[past:]
        times = np.delete(times, np.arange(1, past + 1))
    # A point at the origin must be where the reference is: it cannot jump.
    if times[1] == 0:
        if np.any(np.abs(positions[0] - q_d[cols]) > 1e-9):
            raise TrajectoryError('a point at the start (time_from_start 0) must equal the '
                                  'current desired position (the reference cannot jump)')
        positions, velocities, accelerations = positions[1:], velocities[1:], accelerations[1:]
        times = np.delete(times, 1)
        if len(positions) == 0:
            return JointTrajectory.hold(origin, q_d, before)
    # Knots of the controller joints: the start state, then the points (other joints hold).
    hold = q_d.copy()
    p = np.tile(hold, (len(times), 1))
    v = np.zeros_like(p)
    a = np.zeros_like(p)
    p[0], v[0], a[0] = q_d, dq_d, ddq_d
    p[1:, cols] = positions
    seconds = times * 1e-9
    if not has_v[0]:
        # Positions alone: the C2 spline's velocities and accelerations at the points.
        spline_v, spline_a = _spline_knots(seconds, p[:, cols], dq_d[cols])
        v[1:, cols] = spline_v[1:]
        a[1:, cols] = spline_a[1:]
        a[-1] = 0.0   # the reference holds the last point: it arrives without acceleration
    else:
        v[1:, cols] = velocities
        a[1:, cols] = accelerations
    # The joints the trajectory does not name come to rest where they are commanded now
    # (their rows of p hold q_d; v and a are zero after the start state).
    h = np.diff(seconds)[:, None]   # every segment at once: the same arithmetic per element
    if has_v[0] and not has_a[0]:
        coefficients = _cubic_coefficients(h, p[:-1], v[:-1], p[1:], v[1:])
    else:
        coefficients = _quintic_coefficients(h, p[:-1], v[:-1], a[:-1], p[1:], v[1:], a[1:])
    coefficients = np.ascontiguousarray(np.moveaxis(coefficients, 0, 1))   # (m, 6, n)
    _check_speed(coefficients, np.diff(seconds), cols, names, vmax)
    return JointTrajectory(origin, times, coefficients, p[-1].copy(), before)


_SPEED_GRID = np.linspace(0.0, 1.0, 65)


def _check_speed(coefficients: np.ndarray, durations: np.ndarray, cols: np.ndarray,
                 names: Sequence[str], vmax: np.ndarray) -> None:
    """Refuse a trajectory whose interpolated velocity exceeds the bound somewhere."""
    c = np.moveaxis(coefficients[:, :, cols], 1, 0)[:, :, None, :]   # (6, m, 1, k)
    tau = (durations[:, None] * _SPEED_GRID)[:, :, None]              # (m, grid, 1)
    dq = _velocity(c, tau)                                            # (m, grid, k)
    fast = np.abs(dq) > vmax
    if fast.any():
        k, i, j = np.argwhere(fast)[0]
        raise TrajectoryError(
            f'{names[j]}: the interpolation needs {dq[k, i, j]:.6g} rad/s in segment {k}, '
            f'beyond max_joint_velocity {vmax[j]:.6g} (give the points more time)')
