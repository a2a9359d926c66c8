"""
The ``~/follow_joint_trajectory`` action of the controller node: one server, two types.

The server reads and writes only the fields that control_msgs/action/FollowJointTrajectory
and its mirror tde_msgs/action/FollowJointTrajectory share, so the same code serves either
(:func:`action_type`): control_msgs where it can be imported (a full ROS install, what MoveIt
sends), tde_msgs otherwise (the PyPI wheels have no control_msgs).

Everything runs on the node's control thread, between two control steps: a goal is planned
from the desired state of the last step, as a topic trajectory is, and each step checks the
running goal (:class:`~tde_fuzzy_controller.core.trajectory_goal.GoalMonitor`). How goals
end (as joint_trajectory_controller on jazzy, except where said):

- a goal the controller cannot take (the planner's or the tolerances' refusals, a multi-DOF
  or empty trajectory, reference not hold, not active) is accepted and ends ABORTED at once
  with the error code and the reason in the result: a ROS 2 goal rejection carries no
  reason, and an unexplained rejection is what JTC's users find hardest to debug;
- SUCCEEDED when the goal tolerance is reached; ABORTED with PATH_TOLERANCE_VIOLATED or
  GOAL_TOLERANCE_VIOLATED (the node then holds the measured position);
- a cancel: CANCELED, and the reference stops and holds where it is;
- a new goal, or a trajectory on ``~/joint_trajectory``, preempts the running goal: ABORTED,
  INVALID_GOAL, with what preempted it (JTC lets a topic trajectory silently replace the
  goal's motion and then judges the goal against a trajectory it never sent);
- FAULT or a re-activation of the controller: ABORTED, INVALID_GOAL, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future
from tde_ros_utils.time_msgs import nanoseconds
from trajectory_msgs.msg import JointTrajectoryPoint

from tde_fuzzy_controller.core.joint_trajectory import ErrorCode, TrajectoryError
from tde_fuzzy_controller.core.trajectory_goal import GoalMonitor, GoalOutcome, \
    JointToleranceSpec, resolve_tolerances, ToleranceDefaults

__all__ = ['ACTION_TYPES', 'action_type', 'TrajectoryActionServer']

#: Values of the ``action_type`` parameter.
ACTION_TYPES = ('auto', 'control_msgs', 'tde_msgs')


def action_type(choice: str):
    """
    Return the FollowJointTrajectory type for ``choice`` (one of :data:`ACTION_TYPES`).

    Raises ValueError for ``control_msgs`` where control_msgs cannot be imported.
    """
    if choice not in ACTION_TYPES:
        raise ValueError(f'action_type = {choice!r}: choose one of {", ".join(ACTION_TYPES)}')
    if choice != 'tde_msgs':
        try:
            from control_msgs.action import FollowJointTrajectory
            return FollowJointTrajectory
        except ImportError as err:
            if choice == 'control_msgs':
                raise ValueError(f'action_type = control_msgs: control_msgs cannot be imported '
                                 f'({err}); install ros-jazzy-control-msgs or use tde_msgs'
                                 ) from None
    from tde_msgs.action import FollowJointTrajectory
    return FollowJointTrajectory


def _specs(entries) -> list[JointToleranceSpec]:
    return [JointToleranceSpec(e.name, e.position, e.velocity, e.acceleration)
            for e in entries]


def _point(positions, velocities, accelerations=None) -> JointTrajectoryPoint:
    point = JointTrajectoryPoint()
    point.positions = positions.tolist()
    point.velocities = velocities.tolist()
    if accelerations is not None:
        point.accelerations = accelerations.tolist()
    return point


@dataclass
class _Goal:
    """The goal being executed: its handle, its monitor, and the future its end resolves."""

    handle: Any
    monitor: GoalMonitor
    done: Future
    next_feedback_ns: int


class TrajectoryActionServer:
    """
    ``follow_joint_trajectory`` on ``node`` (the control node; its executor runs it all).

    ``plan(trajectory_msg)`` returns the planned
    :class:`~tde_fuzzy_controller.core.joint_trajectory.JointTrajectory` of a goal (raising
    TrajectoryError), ``refused(error)`` reports a refusal, ``start(trajectory, what)`` makes
    a plan the reference, ``hold_desired()`` stops the reference where it is (cancel) and
    ``defaults()`` returns the current (ToleranceDefaults, feedback period ns). The node calls
    :meth:`step` after each control step and :meth:`preempt` when something else takes the
    reference.
    """

    def __init__(self, node, action, name: str, joints, plan: Callable, refused: Callable,
                 start: Callable, hold_desired: Callable, defaults: Callable):
        self._node = node
        self._action = action
        self._joints = list(joints)
        self._plan = plan
        self._refused = refused
        self._start = start
        self._hold_desired = hold_desired
        self._defaults = defaults
        self._goal: _Goal | None = None
        self._server = ActionServer(node, action, name, execute_callback=self._execute,
                                    goal_callback=lambda request: GoalResponse.ACCEPT,
                                    cancel_callback=self._cancel)

    @property
    def type_name(self) -> str:
        """Return the served type, e.g. ``control_msgs/action/FollowJointTrajectory``."""
        return f'{self._action.__module__.split(".")[0]}/action/{self._action.__name__}'

    @property
    def active_goal(self) -> str:
        """Return the running goal's UUID in hex, '' while none."""
        return bytes(self._goal.handle.goal_id.uuid).hex() if self._goal else ''

    def destroy(self) -> None:
        """End a running goal and destroy the server."""
        self.preempt('the controller is shutting down')
        self._server.destroy()

    async def _execute(self, handle):
        """Plan the goal and wait for its end; runs as a task of the control executor."""
        request = handle.request
        defaults, _ = self._defaults()
        try:
            tolerances = self._tolerances(request, defaults)
            trajectory = self._plan(request.trajectory)
        except TrajectoryError as error:
            self._refused(error)
            handle.abort()
            return self._result(GoalOutcome(False, error.code, str(error)))
        self.preempt('preempted by a new goal')
        goal = _Goal(handle, GoalMonitor(trajectory, tolerances, self._joints), Future(),
                     trajectory.start_ns)
        self._goal = goal
        self._start(trajectory, f'goal {self.active_goal}')
        outcome: GoalOutcome = await goal.done
        if outcome.succeeded:
            handle.succeed()
        elif outcome.code == ErrorCode.SUCCESSFUL and handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.abort()
        return self._result(outcome)

    def _tolerances(self, request, defaults: ToleranceDefaults):
        """Return the goal's tolerances; TrajectoryError for what the controller cannot do."""
        if request.multi_dof_trajectory.points or request.multi_dof_trajectory.joint_names:
            raise TrajectoryError('multi_dof_trajectory: the controller has no multi-DOF '
                                  'joints', ErrorCode.INVALID_JOINTS)
        if request.component_path_tolerance or request.component_goal_tolerance:
            raise TrajectoryError('component tolerances: the controller has no multi-DOF '
                                  'joints', ErrorCode.INVALID_JOINTS)
        if not request.trajectory.points:
            raise TrajectoryError('empty trajectory: a goal needs points (an empty '
                                  'trajectory on ~/joint_trajectory stops and holds)')
        return resolve_tolerances(defaults, _specs(request.path_tolerance),
                                  _specs(request.goal_tolerance),
                                  nanoseconds(request.goal_time_tolerance))

    def _result(self, outcome: GoalOutcome):
        result = self._action.Result()
        result.error_code = outcome.code
        result.error_string = outcome.text
        if outcome.code != ErrorCode.SUCCESSFUL:
            self._node.get_logger().warn(f'goal ended: {outcome.text} (error_code '
                                         f'{outcome.code})')
        return result

    def _cancel(self, handle) -> CancelResponse:
        """Accept a cancel of the running goal: stop and hold, end CANCELED."""
        goal = self._goal
        if goal is None or goal.handle.goal_id != handle.goal_id:
            return CancelResponse.REJECT   # not running (finished, or never started)
        self._hold_desired()
        self._finish(GoalOutcome(False, ErrorCode.SUCCESSFUL, ''))
        self._node.get_logger().info('goal canceled: holding')
        return CancelResponse.ACCEPT

    def _finish(self, outcome: GoalOutcome) -> None:
        goal, self._goal = self._goal, None
        goal.done.set_result(outcome)

    def preempt(self, reason: str) -> None:
        """End the running goal, if any: ABORTED, INVALID_GOAL, ``reason``."""
        if self._goal is not None:
            self._finish(GoalOutcome(False, ErrorCode.INVALID_GOAL, reason))

    def step(self, stamp, t_ns: int, q: np.ndarray, q_d: np.ndarray, dq_d: np.ndarray,
             ddq_d: np.ndarray, core) -> GoalOutcome | None:
        """
        Check the running goal at this control step; return its outcome if it just ended.

        ``core`` is the controller that stepped (its ``e``, ``de`` and ``dq``); feedback is
        published at the monitor rate of the stamps' time.
        """
        goal = self._goal
        if goal is None:
            return None
        outcome = goal.monitor.check(t_ns, q, core.e, core.de)
        if t_ns >= goal.next_feedback_ns:
            _, period_ns = self._defaults()
            goal.next_feedback_ns = t_ns + period_ns
            feedback = self._action.Feedback()
            feedback.header.stamp = stamp
            feedback.joint_names = self._joints
            feedback.desired = _point(q_d, dq_d, ddq_d)
            feedback.actual = _point(q, core.dq)
            feedback.error = _point(core.e, core.de)
            goal.handle.publish_feedback(feedback)
        if outcome is not None:
            self._finish(outcome)
        return outcome
