"""Node tests of ~/follow_joint_trajectory: goals, tolerances, cancel, preemption, refusals."""

from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Duration
from node_harness import JOINTS, send_trajectory, trajectory, trajectory_publisher
import numpy as np
import pytest
from rclpy.action import ActionClient

from tde_msgs.action import FollowJointTrajectory
from tde_msgs.msg import JointTolerance

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node

Result = FollowJointTrajectory.Result
PERIOD = 0.002


def _tolerances(**per_joint):
    return [JointTolerance(name=name, position=value) for name, value in per_joint.items()]


def _goal(names, points, stamp_ns=0, path=(), goal=(), goal_time=0.0):
    msg = FollowJointTrajectory.Goal()
    msg.trajectory = trajectory(names, points, stamp_ns)
    msg.path_tolerance = list(path)
    msg.goal_tolerance = list(goal)
    sec, nanosec = divmod(round(goal_time * 1e9), 10**9)
    msg.goal_time_tolerance = Duration(sec=sec, nanosec=nanosec)
    return msg


class Goals:
    """An action client on the harness's peer, and the feedback it received."""

    def __init__(self, harness):
        self.harness = harness
        self.client = ActionClient(harness.peer, FollowJointTrajectory,
                                   '/tde_fuzzy_controller/follow_joint_trajectory')
        assert harness.spin_until(self.client.server_is_ready)
        self.feedback = []

    def send(self, goal):
        """Send ``goal``; return (goal handle, result future) once the controller took it."""
        node = self.harness.node
        before = node.trajectories_accepted + node.trajectories_rejected
        sent = self.client.send_goal_async(goal, feedback_callback=self.feedback.append)
        assert self.harness.spin_until(sent.done)
        handle = sent.result()
        assert handle.accepted   # every goal is accepted; a refused one ends at once
        assert self.harness.spin_until(
            lambda: node.trajectories_accepted + node.trajectories_rejected > before)
        return handle, handle.get_result_async()

    def wait(self, result):
        """Return (status, result) of a goal that has ended."""
        assert self.harness.spin_until(result.done)
        return result.result().status, result.result().result


def _follow(harness, t0, steps, offset=(0.0, 0.0, 0.0), until=None):
    """Step the controller with the measured position = the last desired one + ``offset``."""
    send, states = harness.send, harness.states
    t = t0
    for _ in range(steps):
        t += PERIOD
        assert send(t, np.add(states[-1].position_desired, offset))
        if until is not None and until():
            break
    return t


def test_a_goal_succeeds_within_its_goal_tolerance_with_feedback(harness):
    goals = Goals(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    _, result = goals.send(_goal(JOINTS, [([0.1, -0.05, 0.02], 200_000_000)],
                                 goal=_tolerances(waist=1e-3, shoulder=1e-3, elbow=1e-3)))
    assert harness.node._action.active_goal
    _follow(harness, 0.0, 200, until=result.done)
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert res.error_code == Result.SUCCESSFUL and res.error_string == ''
    # The end of the trajectory (0.2 s) plus the step it is checked at.
    assert 0.2 <= harness.states[-1].header.stamp.nanosec * 1e-9 <= 0.21
    # Feedback at 20 Hz of the stamps' time: about 4 over 0.2 s, each complete.
    assert 3 <= len(goals.feedback) <= 6
    fb = goals.feedback[-1].feedback
    assert list(fb.joint_names) == JOINTS
    assert len(fb.desired.positions) == len(fb.actual.velocities) == len(fb.error.positions)
    harness.spin_until(lambda: harness.states[-1].active_goal == '')
    assert harness.send(0.3, harness.states[-1].position_desired)
    assert harness.states[-1].active_goal == ''
    assert harness.states[-1].trajectories_accepted == 1


def test_a_path_tolerance_violation_aborts_and_holds_the_measured_position(harness):
    goals = Goals(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    _, result = goals.send(_goal(JOINTS, [([0.3, 0.0, 0.0], 10**9)],
                                 path=_tolerances(waist=0.005)))
    t = _follow(harness, 0.0, 50)
    assert not result.done()
    # The waist lags 0.008 rad behind: beyond its 0.005 rad path tolerance.
    t = _follow(harness, t, 1, offset=(-0.008, 0.0, 0.0))
    measured = harness.node._q.copy()
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_ABORTED
    assert res.error_code == Result.PATH_TOLERANCE_VIOLATED
    assert 'waist position error +0.008' in res.error_string, res.error_string
    assert 'path tolerance 0.005' in res.error_string
    # From the next step on the reference holds where the arm was measured, at rest.
    for k in range(1, 5):
        assert harness.send(t + k * PERIOD, measured)
        np.testing.assert_array_equal(harness.states[-1].position_desired, measured)
        assert not any(harness.states[-1].velocity_desired)


def test_goal_tolerance_not_reached_within_goal_time_aborts(harness):
    goals = Goals(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    _, result = goals.send(_goal(JOINTS, [([0.05, 0.0, 0.0], 100_000_000)],
                                 goal=_tolerances(waist=1e-4), goal_time=0.05))
    # The arm stops 1e-3 rad short of the goal: outside its 1e-4 rad goal tolerance.
    t = _follow(harness, 0.0, 50)
    _follow(harness, t, 100, offset=(-1e-3, 0.0, 0.0), until=result.done)
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_ABORTED
    assert res.error_code == Result.GOAL_TOLERANCE_VIOLATED
    assert 'waist position error' in res.error_string and 'goal tolerance' in res.error_string
    stamp = harness.states[-1].header.stamp
    assert 0.15 < stamp.sec + stamp.nanosec * 1e-9 < 0.16   # end 0.1 s + goal time 0.05 s


def test_cancel_ends_canceled_and_holds(harness):
    goals = Goals(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    handle, result = goals.send(_goal(JOINTS, [([0.3, 0.2, 0.1], 10**9)]))
    t = _follow(harness, 0.0, 100)
    assert harness.states[-1].velocity_desired[0] > 0.0
    canceling = handle.cancel_goal_async()
    assert harness.spin_until(canceling.done)
    assert len(canceling.result().goals_canceling) == 1
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_CANCELED and res.error_code == Result.SUCCESSFUL
    held = list(harness.states[-1].position_desired)
    _follow(harness, t, 10)
    np.testing.assert_array_equal(harness.states[-1].position_desired, held)
    assert not any(harness.states[-1].velocity_desired)


def test_a_new_goal_and_a_topic_trajectory_preempt_the_running_goal(harness):
    goals = Goals(harness)
    pub = trajectory_publisher(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    _, first = goals.send(_goal(JOINTS, [([0.3, 0.0, 0.0], 10**9)]))
    t = _follow(harness, 0.0, 20)
    _, second = goals.send(_goal(JOINTS, [([0.0, 0.3, 0.0], 10**9)]))
    status, res = goals.wait(first)
    assert status == GoalStatus.STATUS_ABORTED and res.error_code == Result.INVALID_GOAL
    assert res.error_string == 'preempted by a new goal'
    t = _follow(harness, t, 20)
    send_trajectory(harness, pub, trajectory(JOINTS, [([0.0, 0.0, 0.3], 10**9)]))
    status, res = goals.wait(second)
    assert status == GoalStatus.STATUS_ABORTED and res.error_code == Result.INVALID_GOAL
    assert res.error_string == 'preempted by a trajectory on ~/joint_trajectory'
    assert harness.node.trajectories_accepted == 3


@pytest.mark.parametrize('goal, code, reason', [
    (_goal(['waist', 'wrist'], [([0.1, 0.1], 10**9)]), Result.INVALID_JOINTS,
     "unknown joints ['wrist']"),
    (_goal(['waist', 'waist'], [([0.1, 0.1], 10**9)]), Result.INVALID_JOINTS, 'duplicate'),
    (_goal(JOINTS, [([0.1, 0.0, 0.0], 10**9)], stamp_ns=1), Result.OLD_HEADER_TIMESTAMP,
     'in the past'),
    (_goal(JOINTS, [([0.1, 9.0, 0.0], 10**9)]), Result.INVALID_GOAL, 'outside its limits'),
    (_goal(JOINTS, [([float('nan'), 0.0, 0.0], 10**9)]), Result.INVALID_GOAL, 'finite'),
    (_goal(JOINTS, [([0.1, 0.0, 0.0], 10**9), ([0.2, 0.0, 0.0], 10**9)]),
     Result.INVALID_GOAL, 'must increase'),
    (_goal(JOINTS, [([2.0, 0.0, 0.0], 10**8)]), Result.INVALID_GOAL, 'max_joint_velocity'),
    (_goal(JOINTS, []), Result.INVALID_GOAL, 'empty trajectory'),
    (_goal(JOINTS, [([0.1, 0.0, 0.0], 10**9)], path=_tolerances(waist=-2.0)),
     Result.INVALID_GOAL, 'path_tolerance[0].position = -2.0'),
    (_goal(JOINTS, [([0.1, 0.0, 0.0], 10**9)], goal=_tolerances(wrist=0.1)),
     Result.INVALID_JOINTS, "unknown joint 'wrist'"),
])
def test_a_refused_goal_ends_aborted_at_once_with_its_code_and_reason(
        harness, goal, code, reason):
    goals = Goals(harness)
    assert harness.send(5.0, [0.0, 0.0, 0.0])   # at 5 s: a stamp of 1 ns is 5 s old
    _, result = goals.send(goal)
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_ABORTED
    assert res.error_code == code and reason in res.error_string, res.error_string
    # Counted and shown in ~/state; the reference did not move.
    assert harness.send(5.002, [0.0, 0.0, 0.0])
    state = harness.states[-1]
    assert state.trajectories_rejected == 1 and state.trajectories_accepted == 0
    assert state.last_trajectory_error == res.error_string
    assert not any(state.position_desired)


@pytest.mark.parametrize('harness', [{'hold_steps': 0}], indirect=True)
def test_fault_aborts_the_running_goal(harness):
    goals = Goals(harness)
    assert harness.send(0.0, [0.0, 0.0, 0.0])
    _, result = goals.send(_goal(JOINTS, [([0.3, 0.0, 0.0], 10**9)]))
    _follow(harness, 0.0, 10)
    harness.send(0.022, [float('nan'), 0.0, 0.0])
    status, res = goals.wait(result)
    assert status == GoalStatus.STATUS_ABORTED and res.error_code == Result.INVALID_GOAL
    assert res.error_string.startswith('stopped by the input supervision: FAULT')


def test_action_type_control_msgs_needs_control_msgs():
    """Here (PyPI wheels) control_msgs is absent: asked for, the node refuses to start."""
    import importlib.util
    from rclpy.parameter import Parameter
    from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode
    from tde_ros_utils.testing import RosTestHarness
    with RosTestHarness() as ros:
        make = lambda: ros.add(TdeFuzzyControllerNode(  # noqa: E731
            context=ros.context, parameter_overrides=[Parameter('action_type',
                                                                value='control_msgs')]))
        if importlib.util.find_spec('control_msgs') is None:
            with pytest.raises(ValueError, match='control_msgs cannot be imported'):
                make()
        else:   # a full ROS install: served (test/test_control_msgs_adapter.py runs a goal)
            assert make()._action.type_name == 'control_msgs/action/FollowJointTrajectory'
