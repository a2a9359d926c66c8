r"""
ROS 2 node ``fault_relay``: injects faults between the lockstep simulator and the controller.

The simulator is started with its topics remapped to ``sim/``::

    ros2 run puma_sim_bridge sim --ros-args -r joint_states:=sim/joint_states \\
        -r effort_controller/commands:=sim/commands
    ros2 run tde_fuzzy_controller fault_relay --ros-args -p drop_fraction:=0.05 -p seed:=1
    ros2 run tde_fuzzy_controller controller

The relay subscribes ``sim/joint_states`` and publishes ``joint_states`` to the controller; it
subscribes the controller's ``effort_controller/commands`` and publishes ``sim/commands``. All
names are relative, so namespaces and remaps apply. Its decisions are made by the ROS-free
core :class:`~tde_experiments.faults.injector.FaultInjector`, which documents the faults and the
lockstep handshake; in short, every state from the simulator gets exactly one command back,
and every decision depends on simulated time, state order and ``seed`` only, never on wall
time. Parameters (all read-only, all faults off by default):

``drop_fraction`` (0..1), ``seed``
    Dropped states are not delivered; the relay answers them with the last forwarded command
    (zero-order hold). Nothing is dropped before the first command has passed.
``delay_spike_period``, ``delay_spike_duration`` (s of simulated time)
    States stamped in ``[n period, n period + duration)``, n >= 1, are held back and answered
    with the last forwarded command; they are then delivered in order in a (flow-controlled)
    burst before the next delivered state, and only the answer to that newest state reaches
    the simulator; the answers to the stale ones are consumed and counted.
``encoder_noise_std`` (rad)
    Seeded Gaussian noise on the positions delivered to the controller.
``disturbance_start``, ``disturbance_duration`` (s of simulated time), ``disturbance_torque``
    (N m per joint)
    Added to the commands sent to the simulator in that window. It acts at the actuator
    input: the simulator clips command plus disturbance to its torque limits.
``executor``
    events (rclpy EventsExecutor) or single_threaded.

The relay connects to ``sim/*`` only once a controller is matched on both of its topics: the
simulator publishes its first state as soon as it has a reader and a writer, and that state
would otherwise go to a relay with nobody behind it (and wait a re-send time-out). The
counters (dropped, delayed, stale answers consumed, disturbed steps, ...) are attributes of
the node and are logged at shutdown.
"""

from __future__ import annotations

import sys

from tde_ros_utils.ros_parameters import declare_parameters
from tde_ros_utils.spin import run_node
from tde_ros_utils.time_msgs import nanoseconds
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tde_experiments.faults.injector import Decision, FaultConfig, FaultInjector, SCHEMA

__all__ = ['FaultRelayNode', 'main']


def _counter(name: str) -> property:
    return property(lambda self: getattr(self.faults, name),
                    doc=f'The core\'s ``{name}`` counter.')


class FaultRelayNode(Node):
    """Thin ROS wrapper around :class:`~tde_experiments.faults.injector.FaultInjector`."""

    states = _counter('states')
    resends = _counter('resends')
    forwarded = _counter('forwarded')
    held_answers = _counter('held_answers')
    dropped = _counter('dropped')
    delayed = _counter('delayed')
    stale = _counter('stale')
    disturbed = _counter('disturbed')
    unsolicited = _counter('unsolicited')

    def __init__(self, **kwargs):
        super().__init__('fault_relay', **kwargs)
        # Dynamic typing (schema): ``delay_spike_period:=1`` is as good as 1.0.
        values = declare_parameters(self, SCHEMA)
        self.executor_kind = values.pop('executor')
        SCHEMA.validate({'executor': self.executor_kind})       # ValueError if bad
        config = FaultConfig.from_values(values)                # ValueError if bad
        self.faults = FaultInjector(config)
        self._warned = {'unsolicited': 0, 'mismatched': 0}

        self._qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._js_pub = self.create_publisher(JointState, 'joint_states', self._qos)
        self._cmd_sub = self.create_subscription(
            Float64MultiArray, 'effort_controller/commands', self._on_command, self._qos)
        self._sim_pub = None
        self._sim_sub = None
        self._cmd = Float64MultiArray()
        self._connect_timer = self.create_timer(0.05, self._connect)
        self.get_logger().info(f'{config.describe()}; waiting for the controller')

    def _connect(self) -> None:
        """Connect to the simulator once a controller reads and writes our topics."""
        if self._sim_sub is not None:
            return
        if not (self._js_pub.get_subscription_count() and
                self._cmd_sub.get_publisher_count()):
            return
        self._connect_timer.cancel()
        self._sim_pub = self.create_publisher(Float64MultiArray, 'sim/commands', self._qos)
        self._sim_sub = self.create_subscription(JointState, 'sim/joint_states', self._on_state,
                                                 self._qos)
        self.get_logger().info(
            f'controller connected: relaying {self._sim_sub.topic_name} -> '
            f'{self._js_pub.topic_name} and {self._cmd_sub.topic_name} -> '
            f'{self._sim_pub.topic_name}')

    # -- relay -------------------------------------------------------------------------------

    def _on_state(self, msg: JointState) -> None:
        self._publish(self.faults.on_state(nanoseconds(msg.header.stamp), msg.position, msg))

    def _on_command(self, msg: Float64MultiArray) -> None:
        faults = self.faults
        self._publish(faults.on_command(msg.data))
        if faults.unsolicited != self._warned['unsolicited']:
            self._warn_on('unsolicited', 'command from the controller answers no state (a '
                                         'late answer after a re-send?): not forwarded')
        if faults.mismatched != self._warned['mismatched']:
            self._warn_on('mismatched', 'command of another length than disturbance_torque '
                                        f'({len(faults.config.disturbance_torque)}): '
                                        'forwarded without the disturbance')

    def _publish(self, decision: Decision) -> None:
        d = decision.deliver
        if d is not None:
            msg = d.payload  # the simulator's message, ours to change
            if self.faults.noisy:
                msg.position = d.positions
            self._js_pub.publish(msg)
        if decision.answer is not None:
            self._cmd.data = decision.answer
            self._sim_pub.publish(self._cmd)

    def _warn_on(self, counter: str, text: str) -> None:
        count = getattr(self.faults, counter)
        self._warned[counter] = count
        self.get_logger().warn(f'{text} ({count} so far)', throttle_duration_sec=1.0)

    def destroy_node(self):
        """Log the counters, then destroy the node."""
        self.get_logger().info(f'stopped after {self.faults.summary()}')
        return super().destroy_node()


def main(args=None) -> int:
    """Run the relay node until shut down; return the exit code."""
    return run_node(FaultRelayNode, 'fault_relay', lambda node: node.executor_kind, args)


if __name__ == '__main__':
    sys.exit(main())
