"""
Run in the control_msgs stand-in's environment by test_control_msgs_adapter.py: a goal sent
with control_msgs' type to the controller node, in-process (prints one JSON line).

Not a test module itself: the stand-in must be on the paths before rclpy loads the types.
"""

import json
import sys

from action_msgs.msg import GoalStatus
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTolerance
from rclpy.action import ActionClient
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode
from tde_msgs.msg import ControllerState
from tde_ros_utils.testing import RosTestHarness
from trajectory_msgs.msg import JointTrajectoryPoint

JOINTS = ['waist', 'shoulder', 'elbow']


def run(action_type: str) -> dict:
    """Return what a control_msgs client saw of the node (two goals)."""
    with RosTestHarness() as ros:
        node = ros.add(TdeFuzzyControllerNode(context=ros.context, parameter_overrides=[
            Parameter('action_type', value=action_type), Parameter('state_timeout', value=5.0)]))
        out = {'served': node._action.type_name}
        if action_type == 'tde_msgs':
            return out
        peer = ros.create_node('peer')
        states = []
        peer.create_subscription(ControllerState, '/tde_fuzzy_controller/state',
                                 states.append, 100)
        pub = peer.create_publisher(JointState, '/joint_states', 10)
        client = ActionClient(peer, FollowJointTrajectory,
                              '/tde_fuzzy_controller/follow_joint_trajectory')
        assert ros.spin_until(lambda: client.server_is_ready() and
                              pub.get_subscription_count() > 0)

        def send(k, q):
            msg = JointState(name=JOINTS, position=[float(x) for x in q])
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(2_000_000 * k, 10**9)
            n = len(states)
            pub.publish(msg)
            assert ros.spin_until(lambda: len(states) > n)

        def goal(names, positions, tolerance):
            g = FollowJointTrajectory.Goal()
            g.trajectory.joint_names = names
            p = JointTrajectoryPoint(positions=positions)
            p.time_from_start.nanosec = 100_000_000
            g.trajectory.points = [p]
            g.goal_tolerance = [JointTolerance(name='waist', position=tolerance)]
            sent = client.send_goal_async(g)
            assert ros.spin_until(sent.done)
            return sent.result().get_result_async()

        send(0, [0.0, 0.0, 0.0])
        refused = goal(['waist', 'wrist'], [0.1, 0.1], 1e-3)
        assert ros.spin_until(refused.done)
        result = goal(JOINTS, [0.1, 0.0, 0.0], 1e-3)
        assert ros.spin_until(lambda: node.trajectories_accepted == 1)
        for k in range(1, 200):
            send(k, states[-1].position_desired)
            if result.done():
                break
        assert ros.spin_until(result.done)
        for name, future in (('refused', refused), ('goal', result)):
            response = future.result()
            out[name] = {'status': response.status,
                         'succeeded': response.status == GoalStatus.STATUS_SUCCEEDED,
                         'error_code': response.result.error_code,
                         'error_string': response.result.error_string,
                         'type': type(response.result).__module__}
        return out


if __name__ == '__main__':
    print(json.dumps({kind: run(kind) for kind in sys.argv[1:]}))
