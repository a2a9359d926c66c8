"""The shared rclpy test harness: isolation, spinning and clean-up."""

import os

import pytest
from std_msgs.msg import Float64MultiArray

from tde_ros_utils.testing import RosTestHarness

pytestmark = pytest.mark.node


def test_two_harnesses_are_on_different_reserved_domains():
    with RosTestHarness() as a, RosTestHarness() as b:
        assert a.domain_id != b.domain_id
        assert a.context.get_domain_id() == a.domain_id
        assert b.context.get_domain_id() == b.domain_id
        assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_messages_flow_and_everything_is_shut_down_on_exit(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    polled = []
    with RosTestHarness() as ros:
        ros.polls.append(lambda: polled.append(1))
        received = []
        sub_node = ros.create_node('listener')
        sub_node.create_subscription(Float64MultiArray, 'x', received.append, 10)
        pub = ros.create_node('talker').create_publisher(Float64MultiArray, 'x', 10)
        assert ros.spin_until(lambda: pub.get_subscription_count() > 0)
        pub.publish(Float64MultiArray(data=[1.0]))
        assert ros.spin_until(lambda: received)
        assert not ros.spin_until(lambda: False, timeout=0.05)
        context = ros.context
    assert list(received[0].data) == [1.0] and polled
    assert not context.ok()
    assert not list(sub_node.subscriptions)  # the node was destroyed
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_a_failing_body_still_releases_everything():
    with pytest.raises(OSError, match='from the test'):
        with RosTestHarness() as ros:
            context = ros.context
            raise OSError('from the test')
    assert not context.ok()
