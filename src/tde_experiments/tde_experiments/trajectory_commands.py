"""
Commanding the controller's trajectory interface from a closed-loop run (the harness).

:class:`Commander` publishes on ``/tde_fuzzy_controller/joint_trajectory``, sends
``follow_joint_trajectory`` goals and cancels them from the harness's node, inside the
events of :func:`~tde_experiments.harness.run_closed_loop` (the simulator is paused there,
so each command takes effect at a known step). Results arrive while the run goes on and
are kept in :class:`GoalRecord`; ``states`` keeps the controller's trajectory counters.
The message builders take plain lists and seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Sequence

from tde_ros_utils.time_msgs import sec_nanosec

__all__ = ['Commander', 'GoalRecord', 'goal_message', 'tolerances', 'trajectory_message']

CONTROLLER = '/tde_fuzzy_controller'


def _duration(seconds: float):
    from builtin_interfaces.msg import Duration
    sec, nanosec = sec_nanosec(seconds)
    return Duration(sec=sec, nanosec=nanosec)


def trajectory_message(joints: Sequence[str], points: Sequence[tuple[Sequence[float], float]],
                       start: float = 0.0):
    """
    Return a trajectory_msgs/JointTrajectory of (positions, time_from_start s) points.

    ``start``: the header stamp, s (0: start now, as JTC).
    """
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    msg = JointTrajectory()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec_nanosec(start)
    msg.joint_names = list(joints)
    msg.points = [JointTrajectoryPoint(positions=[float(x) for x in positions],
                                       time_from_start=_duration(t)) for positions, t in points]
    return msg


def tolerances(**position: float) -> list:
    """Return tde_msgs/JointTolerance entries, a position tolerance (rad) per joint named."""
    from tde_msgs.msg import JointTolerance
    return [JointTolerance(name=name, position=float(value)) for name, value in position.items()]


def goal_message(trajectory, path=(), goal=(), goal_time: float = 0.0):
    """Return a tde_msgs FollowJointTrajectory goal (tolerances from :func:`tolerances`)."""
    from tde_msgs.action import FollowJointTrajectory
    msg = FollowJointTrajectory.Goal()
    msg.trajectory = trajectory
    msg.path_tolerance = list(path)
    msg.goal_tolerance = list(goal)
    msg.goal_time_tolerance = _duration(goal_time)
    return msg


@dataclass
class GoalRecord:
    """One goal sent: its handle, and its status and result once it has ended."""

    handle: object = None
    status: int | None = None          # action_msgs/GoalStatus, once ended
    error_code: int | None = None
    error_string: str = ''
    feedback: list = field(default_factory=list)

    @property
    def ended(self) -> bool:
        """Return whether the result has arrived."""
        return self.status is not None


class Commander:
    """The trajectory topic, the action client and a state reader on ``loop.node``."""

    def __init__(self, loop, timeout: float = 10.0):
        from rclpy.action import ActionClient
        from tde_msgs.action import FollowJointTrajectory
        from tde_msgs.msg import ControllerState
        from trajectory_msgs.msg import JointTrajectory
        self.loop = loop
        self.timeout = timeout
        node = loop.node
        self._pub = node.create_publisher(JointTrajectory, f'{CONTROLLER}/joint_trajectory',
                                          10)
        self._client = ActionClient(node, FollowJointTrajectory,
                                    f'{CONTROLLER}/follow_joint_trajectory')
        self.state = None   # the newest ControllerState (counters, last error, goal)
        node.create_subscription(ControllerState, f'{CONTROLLER}/state', self._on_state, 10)
        loop.spin_until(lambda: self._pub.get_subscription_count() > 0 and
                        self._client.server_is_ready(), timeout, 'the trajectory interface')

    def _on_state(self, msg) -> None:
        self.state = msg

    def publish(self, trajectory) -> None:
        """Publish ``trajectory`` on the topic; the controller takes it before the next step."""
        self._pub.publish(trajectory)
        # A moment for it to arrive: the simulator is paused, so no step is missed.
        time.sleep(0.05)
        self.loop.spin_once(0.05)

    def send(self, goal) -> GoalRecord:
        """Send ``goal``; return its record once the controller has taken or refused it."""
        record = GoalRecord()
        sent = self._client.send_goal_async(goal, feedback_callback=record.feedback.append)
        self.loop.spin_until(sent.done, self.timeout, 'the goal response')
        record.handle = sent.result()
        result = record.handle.get_result_async()
        result.add_done_callback(lambda f: self._ended(record, f.result()))
        # The controller plans an accepted goal right after its response.
        time.sleep(0.05)
        self.loop.spin_once(0.05)
        return record

    @staticmethod
    def _ended(record: GoalRecord, response) -> None:
        record.error_code = response.result.error_code
        record.error_string = response.result.error_string
        record.status = response.status

    def cancel(self, record: GoalRecord) -> None:
        """Cancel the goal of ``record`` and wait for the controller's answer."""
        canceling = record.handle.cancel_goal_async()
        self.loop.spin_until(canceling.done, self.timeout, 'the cancel response')
