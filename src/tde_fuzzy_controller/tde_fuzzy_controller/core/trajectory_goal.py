"""
Execution monitoring of a trajectory goal, as joint_trajectory_controller (JTC) does, ROS-free.

A goal of ``follow_joint_trajectory`` carries tolerances besides its trajectory. This module
resolves them against the controller's defaults (:class:`ToleranceDefaults`, from the
``constraints.*`` parameters) and checks each control step (:class:`GoalMonitor`):

- before the trajectory's end, every joint's |q_d - q| must stay within its *path* position
  tolerance and |dq_d - dq| within its path velocity tolerance; a violation ends the goal
  with PATH_TOLERANCE_VIOLATED (the caller then holds the measured position);
- from the end on, the goal SUCCEEDS at the first step where every joint is within its
  *goal* position tolerance of the last point and slower than its goal velocity tolerance
  (by default ``stopped_velocity_tolerance``); if that has not happened ``goal_time`` after
  the end, it ends with GOAL_TOLERANCE_VIOLATED; ``goal_time`` 0 waits for ever.

Tolerance values follow control_msgs/JointTolerance: 0 (or a joint not listed) takes the
default, -1 erases the check, a positive value is the bound; anything else is refused. Every
bound is per controller joint; ``inf`` means unchecked. Times are integer nanoseconds.
Acceleration tolerances are accepted and not checked: the controller measures positions only.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.checks import check_joints
from tde_fuzzy_controller.core.joint_trajectory import (ErrorCode, JointTrajectory, NS,
                                                        TrajectoryError)

__all__ = ['GoalMonitor', 'GoalOutcome', 'JointToleranceSpec', 'Tolerances',
           'ToleranceDefaults', 'resolve_tolerances']


@dataclass(frozen=True)
class JointToleranceSpec:
    """One entry of a goal's tolerance list (control_msgs/JointTolerance's fields)."""

    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


@dataclass(frozen=True)
class ToleranceDefaults:
    """
    The controller's tolerances, per joint (the ``constraints.*`` parameters).

    ``path_position``, ``goal_position`` (rad) and ``stopped_velocity`` (rad/s, the default
    goal velocity tolerance): 0 means unchecked, as in JTC. ``goal_time_ns``: how long after
    the trajectory's end the goal tolerance may still be reached; 0 waits for ever.
    """

    joints: tuple[str, ...]
    path_position: tuple[float, ...]
    goal_position: tuple[float, ...]
    stopped_velocity: float = 0.01
    goal_time_ns: int = 0

    def validate(self) -> None:
        """Raise ValueError naming the first invalid field."""
        n = check_joints(self.joints)
        for name in ('path_position', 'goal_position'):
            values = getattr(self, name)
            if len(values) != n or not all(math.isfinite(v) and v >= 0.0 for v in values):
                raise ValueError(f'{name}: expected {n} finite numbers >= 0 (one per joint)')
        if not (math.isfinite(self.stopped_velocity) and self.stopped_velocity >= 0.0):
            raise ValueError(f'stopped_velocity = {self.stopped_velocity!r}: must be >= 0')
        if not isinstance(self.goal_time_ns, int) or self.goal_time_ns < 0:
            raise ValueError(f'goal_time_ns = {self.goal_time_ns!r}: must be an integer >= 0')


@dataclass(frozen=True)
class Tolerances:
    """The bounds one goal is checked against, per controller joint; ``inf``: unchecked."""

    path_position: np.ndarray
    path_velocity: np.ndarray
    goal_position: np.ndarray
    goal_velocity: np.ndarray
    goal_time_ns: int


def _unchecked_if_zero(values: Sequence[float]) -> np.ndarray:
    array = np.array(values, dtype=float)
    array[array == 0.0] = np.inf
    return array


def _apply(bounds: np.ndarray, value: float, label: str) -> None:
    """Apply one goal value (0 default, -1 erase, > 0 bound) to ``bounds`` in place."""
    if value == 0.0:
        return
    if value == -1.0:
        bounds[:] = np.inf
    elif math.isfinite(value) and value > 0.0:
        bounds[:] = value
    else:
        raise TrajectoryError(f'{label} = {value!r}: a tolerance must be > 0, 0 (the '
                              'default) or -1 (not checked)', ErrorCode.INVALID_GOAL)


def resolve_tolerances(defaults: ToleranceDefaults, path: Sequence[JointToleranceSpec],
                       goal: Sequence[JointToleranceSpec], goal_time_ns: int) -> Tolerances:
    """
    Return the tolerances of a goal: its ``path`` and ``goal`` entries over ``defaults``.

    ``goal_time_ns`` is the goal's goal_time_tolerance (0: the default). Raises
    TrajectoryError with its code:
    INVALID_JOINTS for a name the controller does not have, INVALID_GOAL for a value that
    is neither > 0, 0 nor -1, or a negative goal time.
    """
    joints = defaults.joints
    tolerances = {
        'path_position': _unchecked_if_zero(defaults.path_position),
        'path_velocity': np.full(len(joints), np.inf),
        'goal_position': _unchecked_if_zero(defaults.goal_position),
        'goal_velocity': _unchecked_if_zero([defaults.stopped_velocity] * len(joints)),
    }
    for kind, entries in (('path', path), ('goal', goal)):
        for k, entry in enumerate(entries):
            if entry.name not in joints:
                raise TrajectoryError(f'{kind}_tolerance[{k}]: unknown joint {entry.name!r}; '
                                      f'the controller has {list(joints)}',
                                      ErrorCode.INVALID_JOINTS)
            i = joints.index(entry.name)
            for field in ('position', 'velocity'):
                _apply(tolerances[f'{kind}_{field}'][i:i + 1], float(getattr(entry, field)),
                       f'{kind}_tolerance[{k}].{field}')
            # Checked for its form only: the controller measures no acceleration.
            _apply(np.zeros(1), float(entry.acceleration), f'{kind}_tolerance[{k}].acceleration')
    if goal_time_ns < 0:
        raise TrajectoryError(f'goal_time_tolerance = {goal_time_ns / NS:g} s: must be >= 0')
    return Tolerances(goal_time_ns=int(goal_time_ns) or defaults.goal_time_ns, **tolerances)


@dataclass(frozen=True)
class GoalOutcome:
    """How a goal ended: ``succeeded`` or not, the error code and its text."""

    succeeded: bool
    code: int
    text: str


class GoalMonitor:
    """
    Checks one goal's trajectory each control step; :meth:`check` says when it has ended.

    ``joints`` names the columns of the arrays :meth:`check` receives (controller order).
    """

    def __init__(self, trajectory: JointTrajectory, tolerances: Tolerances,
                 joints: Sequence[str]):
        self.trajectory = trajectory
        self.tolerances = tolerances
        self.joints = tuple(joints)
        self._final = trajectory.final_positions

    def check(self, t_ns: int, q: np.ndarray, position_error: np.ndarray,
              velocity_error: np.ndarray) -> GoalOutcome | None:
        """
        Return the outcome at the sample ``t_ns`` (ns), or None while the goal runs.

        ``q`` is the measured position, ``position_error`` q_d - q and ``velocity_error``
        dq_d - dq of this step (rad, rad/s).
        """
        tol = self.tolerances
        end = self.trajectory.end_ns
        if t_ns < end:
            bad = self._first_outside(position_error, tol.path_position)
            if bad is not None:
                return self._violation(ErrorCode.PATH_TOLERANCE_VIOLATED, 'path', bad,
                                       'position', position_error, tol.path_position)
            bad = self._first_outside(velocity_error, tol.path_velocity)
            if bad is not None:
                return self._violation(ErrorCode.PATH_TOLERANCE_VIOLATED, 'path', bad,
                                       'velocity', velocity_error, tol.path_velocity)
            return None
        # From the end on the reference is the last point: the error is measured against it.
        goal_error = self._final - q
        bad_p = self._first_outside(goal_error, tol.goal_position)
        bad_v = self._first_outside(velocity_error, tol.goal_velocity)
        if bad_p is None and bad_v is None:
            return GoalOutcome(True, ErrorCode.SUCCESSFUL, '')
        late = t_ns - end
        if tol.goal_time_ns and late > tol.goal_time_ns:
            if bad_p is not None:
                outcome = self._violation(ErrorCode.GOAL_TOLERANCE_VIOLATED, 'goal', bad_p,
                                          'position', goal_error, tol.goal_position)
            else:
                outcome = self._violation(ErrorCode.GOAL_TOLERANCE_VIOLATED, 'goal', bad_v,
                                          'velocity', velocity_error, tol.goal_velocity)
            return GoalOutcome(False, outcome.code,
                               f'{outcome.text}, {late / NS:.3f} s after the trajectory '
                               f'ended (goal_time_tolerance {tol.goal_time_ns / NS:g} s)')
        return None

    @staticmethod
    def _first_outside(error: np.ndarray, bound: np.ndarray) -> int | None:
        outside = np.abs(error) > bound
        return int(np.argmax(outside)) if outside.any() else None

    def _violation(self, code: int, kind: str, i: int, field: str, error: np.ndarray,
                   bound: np.ndarray) -> GoalOutcome:
        unit = 'rad' if field == 'position' else 'rad/s'
        return GoalOutcome(False, code, f'{self.joints[i]} {field} error {error[i]:+.6g} '
                           f'{unit} outside its {kind} tolerance {bound[i]:.6g} {unit}')
