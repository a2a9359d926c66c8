"""Node tests of tde_fuzzy_controller with rclpy in-process (no other process)."""

import os

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tde_fuzzy_controller.node import TdeFuzzyControllerNode
from tde_msgs.msg import ControllerState

JOINTS = ['waist', 'shoulder', 'elbow']


@pytest.fixture
def harness():
    """Start the controller node and a peer that feeds it states and records its output."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=41)  # this suite's own domain
    node = TdeFuzzyControllerNode(context=context)
    peer = rclpy.create_node('peer', context=context)
    commands, states = [], []
    peer.create_subscription(Float64MultiArray, '/effort_controller/commands',
                             lambda m: commands.append(list(m.data)), 10)
    peer.create_subscription(ControllerState, '/tde_fuzzy_controller/state',
                             states.append, 10)
    pub = peer.create_publisher(JointState, '/joint_states', 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(peer)

    def spin_until(predicate, timeout=5.0):
        import time
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            executor.spin_once(timeout_sec=0.01)
        return predicate()

    # Wait for discovery between the two nodes.
    assert spin_until(lambda: pub.get_subscription_count() > 0 and
                      node._cmd_pub.get_subscription_count() > 0)

    def send(t, positions, names=JOINTS, effort=None):
        msg = JointState()
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
        msg.name = list(names)
        msg.position = [float(x) for x in positions]
        if effort is not None:
            msg.effort = [float(x) for x in effort]
        before, before_states = len(commands), len(states)
        pub.publish(msg)
        spin_until(lambda: len(commands) > before and len(states) > before_states,
                   timeout=0.5)
        return len(commands) > before

    yield node, send, commands, states
    executor.shutdown()
    node.destroy_node()
    peer.destroy_node()
    rclpy.shutdown(context=context)


def test_first_state_is_answered_with_the_seeded_holding_torque(harness):
    node, send, commands, states = harness
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    np.testing.assert_allclose(commands[-1], [0.0, 20.0, 5.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING


def test_reordered_names_are_mapped_by_name(harness):
    node, send, commands, _ = harness
    assert send(0.0, [0.0, 0.0, 0.0], effort=[1.0, 2.0, 3.0])
    # Elbow first: the output is still in the controller's joint order.
    assert send(0.002, [3.0, 1.0, 2.0], names=['elbow', 'waist', 'shoulder'],
                effort=[3.0, 1.0, 2.0])
    np.testing.assert_allclose(node._q, [1.0, 2.0, 3.0])


@pytest.mark.parametrize('names, positions', [
    (['waist', 'shoulder'], [0.0, 0.0]),
    (JOINTS, [0.0, float('nan'), 0.0]),
    (JOINTS, [0.0, 0.0]),
], ids=['missing-joint', 'nan-position', 'short-positions'])
def test_bad_states_are_rejected_and_nothing_is_published(harness, names, positions):
    node, send, commands, _ = harness
    assert not send(0.0, positions, names=names)
    assert node.rejected == 1
    assert commands == []


def test_duplicate_stamp_is_answered_again_but_not_processed_twice(harness):
    node, send, commands, _ = harness
    assert send(0.0, [0.0, 0.0, 0.0])
    assert send(0.0, [0.0, 0.0, 0.0])
    assert node.steps == 1
    assert commands[0] == commands[1]


def test_faster_stream_is_decimated(harness):
    node, send, commands, _ = harness
    send(0.0, [0.0, 0.0, 0.0])
    send(0.001, [0.0, 0.0, 0.0])      # 1 kHz sample: skipped
    send(0.002, [0.0, 0.0, 0.0])
    assert node.steps == 2


@pytest.mark.parametrize('param, match', [
    (Parameter('kp', value=[1.0, 2.0]), 'kp: expected 3'),
    (Parameter('m_bar', value=[0.7, -1.0, 0.3]), r'm_bar\[1\]'),
    (Parameter('law', value='pid'), 'unknown law'),
    (Parameter('effort_limits', value=[1.0, float('nan'), 1.0]), 'finite'),
    (Parameter('control_rate', value=0.0), 'control_rate'),
    (Parameter('initial_effort', value='gravity'), 'initial_effort'),
], ids=['kp-length', 'mbar-negative', 'law', 'limits-nan', 'rate', 'initial-effort'])
def test_invalid_parameters_are_rejected_with_a_reason(harness, param, match):
    import re
    node = harness[0]
    before = node._core.config
    result = node.set_parameters([param])[0]
    assert not result.successful
    assert re.search(match, result.reason), result.reason
    assert node._core.config is before


def test_valid_parameter_change_reaches_the_core(harness):
    node = harness[0]
    assert node.set_parameters([Parameter('kp', value=[50.0, 60.0, 70.0])])[0].successful
    assert node._core.config.kp == (50.0, 60.0, 70.0)
    assert list(node.get_parameter('kp').value) == [50.0, 60.0, 70.0]


def test_joints_parameter_is_read_only(harness):
    node = harness[0]
    result = node.set_parameters([Parameter('joints', value=['a', 'b', 'c'])])[0]
    assert not result.successful
