"""
ROS 2 node ``trajectory_publisher``: waypoints from a params YAML, sent in a loop.

Like ros2_controllers_test_nodes' publisher for joint_trajectory_controller: every
``wait_sec_between_publish`` s of the node's clock (simulated time under ``use_sim_time``)
it publishes the next goal of ``goal_names`` as a one-point trajectory_msgs/JointTrajectory
on ``/<controller_name>/joint_trajectory``, reached in ``time_from_start`` s, stamped zero
(start now). The controller interpolates from its current desired state; a goal it refuses
is in its log and ``~/state``. The parameters are in ``trajectory_publisher_parameters.yaml``
and ``config/trajectory_publisher.yaml``; each is checked at start-up, with a reason.
"""

from __future__ import annotations

import math
import sys

from builtin_interfaces.msg import Duration
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from tde_ros_utils.parameter_schema import load_schema
from tde_ros_utils.ros_parameters import declare_parameters, descriptor
from tde_ros_utils.spin import run_node
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

__all__ = ['TrajectoryPublisher', 'main']

SCHEMA = load_schema('tde_fuzzy_controller.ros', 'trajectory_publisher_parameters.yaml')


class TrajectoryPublisher(Node):
    """Publish the goals of ``goal_names`` in turn, ``loops`` times (0: for ever)."""

    def __init__(self, **kwargs):
        super().__init__('trajectory_publisher', **kwargs)
        values = declare_parameters(self, SCHEMA, [n for n in SCHEMA.parameters
                                                   if n != 'goal_names'])
        # Typed by hand: rclpy would take the empty default for a byte array.
        values['goal_names'] = self._declared_or_none(
            'goal_names', Parameter.Type.STRING_ARRAY, SCHEMA.parameters['goal_names']) or []
        mapped = SCHEMA.mapped['goals']
        for name in values['goal_names']:
            values[f'goals.{name}'] = self._declared_or_none(
                f'goals.{name}', Parameter.Type.DOUBLE_ARRAY, mapped)
        self._goals = self._check(values)
        self._joints = list(values['joints'])
        self._move = float(values['time_from_start'])
        self._loops = int(values['loops'])
        self.sent = 0
        topic = f'/{values["controller_name"].strip("/")}/joint_trajectory'
        self._pub = self.create_publisher(
            JointTrajectory, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.done = False
        self._timer = self.create_timer(float(values['wait_sec_between_publish']),
                                        self._publish)
        self.get_logger().info(f'{len(self._goals)} goals for {self._joints} on {topic}, '
                               f'every {values["wait_sec_between_publish"]} s')

    def _declared_or_none(self, name: str, kind: Parameter.Type, spec):
        """Declare ``name`` of type ``kind`` without a default; its value, None if unset."""
        self.declare_parameter(name, kind, descriptor(spec))
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:
            return None

    @staticmethod
    def _check(values) -> list[tuple[str, list[float]]]:
        """Return the goals as (name, positions); ValueError naming the bad parameter."""
        names = values['goal_names']
        if not names:
            raise ValueError('goal_names: empty; name at least one goal (see '
                             'config/trajectory_publisher.yaml)')
        for name in names:
            if values[f'goals.{name}'] is None:
                raise ValueError(f'goals.{name}: not given (goal_names names it)')
        SCHEMA.validate(values)
        if values['wait_sec_between_publish'] < values['time_from_start']:
            raise ValueError(f'wait_sec_between_publish = {values["wait_sec_between_publish"]}'
                             f' s: must be at least time_from_start = '
                             f'{values["time_from_start"]} s')
        goals = []
        for name in names:
            positions = [float(x) for x in values[f'goals.{name}']]
            if not all(math.isfinite(x) for x in positions):
                raise ValueError(f'goals.{name} = {positions}: positions must be finite')
            goals.append((name, positions))
        return goals

    def _publish(self) -> None:
        if self.done:
            return
        name, positions = self._goals[self.sent % len(self._goals)]
        msg = JointTrajectory()
        msg.joint_names = self._joints
        sec = int(self._move)
        msg.points = [JointTrajectoryPoint(
            positions=positions,
            time_from_start=Duration(sec=sec, nanosec=round((self._move - sec) * 1e9)))]
        self._pub.publish(msg)
        self.sent += 1
        self.get_logger().info(f'goal {name}: {positions} in {self._move} s')
        if self._loops and self.sent >= self._loops * len(self._goals):
            self.done = True
            self._timer.cancel()
            # Exit once the last move is over (a script's `loops: 1` then ends by itself).
            self._timer = self.create_timer(self._move, self._finish)

    def _finish(self) -> None:
        self._timer.cancel()
        self.get_logger().info(f'{self.sent} goals sent: done')
        self.context.try_shutdown()


def main(args=None) -> int:
    """Run the publisher until shut down; return the exit code."""
    return run_node(TrajectoryPublisher, 'trajectory_publisher', 'single_threaded', args)


if __name__ == '__main__':
    sys.exit(main())
