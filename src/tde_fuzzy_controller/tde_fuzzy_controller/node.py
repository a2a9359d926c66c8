"""
ROS 2 node ``tde_fuzzy_controller``: JointState in, effort commands out, at 500 Hz.

The node only converts messages and parameters to calls of the ROS-free core
(:mod:`.laws`, :mod:`.trajectory`) and back. Each JointState that is new and at least one
control period after the last one processed triggers one control step; a faster stream is
decimated. The step is event-driven, so in lockstep with the simulator the loop runs as fast as
the two processes can answer each other.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from tde_msgs.msg import ControllerState

from .config import ControllerConfig, LAWS
from .laws import TdeController
from .trajectory import ProfileConfig, QuinticProfile

__all__ = ['TdeFuzzyControllerNode', 'main']

_DEFAULTS = ControllerConfig()
_INITIAL_EFFORT = ('joint_state', 'zero')

# name -> (default, description, read_only)
_PARAMETERS = {
    'joints': (list(_DEFAULTS.joints),
               'Joint names; order of every per-joint parameter and of the published efforts.',
               True),
    'law': (_DEFAULTS.law, f'Control law: one of {", ".join(LAWS)}.', False),
    'kp': (list(_DEFAULTS.kp), 'KP of the desired error dynamics, 1/s^2, per joint.', False),
    'kd': (list(_DEFAULTS.kd), 'KD of the desired error dynamics, 1/s, per joint.', False),
    'm_bar': (list(_DEFAULTS.m_bar), 'Diagonal of the constant inertia M-bar, kg m^2.', False),
    'effort_limits': (list(_DEFAULTS.effort_limits),
                      'Symmetric torque limits, N m, per joint: efforts are clipped to them.',
                      False),
    'control_rate': (500.0, 'Control rate, Hz (L = 1/rate); faster states are decimated.',
                     False),
    'initial_effort': ('joint_state',
                       'Seed of tau(t-L) at activation: joint_state (the effort the robot '
                       'reports, so the arm does not sag) or zero.', False),
    'trajectory.targets_deg': (list(_DEFAULTS.trajectory.targets_deg),
                               'Built-in reference: displacements, deg, each visited out and '
                               'back from the activation position.', False),
    'trajectory.move_duration': (_DEFAULTS.trajectory.move_duration,
                                 'Built-in reference: duration of each quintic move, s.', False),
}


def _stamp_seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class TdeFuzzyControllerNode(Node):
    """Thin ROS wrapper around :class:`~tde_fuzzy_controller.laws.TdeController`."""

    def __init__(self, **kwargs):
        super().__init__('tde_fuzzy_controller', **kwargs)
        for name, (default, description, read_only) in _PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=description, read_only=read_only))
        values = {name: self.get_parameter(name).value for name in _PARAMETERS}
        config, extra = self._build(values)  # raises on a bad YAML: the node does not start
        self._config = config
        self._period = 1.0 / extra['control_rate']
        self._initial_effort = extra['initial_effort']
        self._core = TdeController(config)
        self._profile: QuinticProfile | None = None
        n = config.n
        self._q = np.zeros(n)
        self._q_d = np.zeros(n)
        self._dq_d = np.zeros(n)
        self._ddq_d = np.zeros(n)
        self._index: np.ndarray | None = None   # JointState position index per joint
        self._index_names: list[str] | None = None
        self._t0 = 0.0
        self._t_last: float | None = None
        self._active = False
        self.steps = 0
        self.rejected = 0
        self.add_on_set_parameters_callback(self._on_set_parameters)

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._cmd_pub = self.create_publisher(
            Float64MultiArray, 'effort_controller/commands', qos)
        self._state_pub = self.create_publisher(
            ControllerState, '~/state', QoSProfile(depth=100))
        self._sub = self.create_subscription(JointState, 'joint_states', self._on_joint_state,
                                             qos)
        self._cmd = Float64MultiArray()
        self._cmd.data = [0.0] * n
        self._state = ControllerState()
        self._state.joint_names = list(config.joints)
        self.get_logger().info(
            f'law={config.law} joints={list(config.joints)} rate={extra["control_rate"]} Hz; '
            'waiting for /joint_states')

    # -- parameters -------------------------------------------------------------------------

    @staticmethod
    def _build(values: dict) -> tuple[ControllerConfig, dict]:
        """Build and validate a configuration from parameter values; raise ValueError."""
        def floats(name):
            return tuple(float(v) for v in values[name])
        config = ControllerConfig(
            joints=tuple(values['joints']), law=values['law'], kp=floats('kp'),
            kd=floats('kd'), m_bar=floats('m_bar'), effort_limits=floats('effort_limits'),
            trajectory=ProfileConfig(targets_deg=floats('trajectory.targets_deg'),
                                     move_duration=float(values['trajectory.move_duration'])))
        config.validate()
        rate = float(values['control_rate'])
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'control_rate = {rate}: must be a finite number > 0 Hz')
        if values['initial_effort'] not in _INITIAL_EFFORT:
            raise ValueError(f'initial_effort = {values["initial_effort"]!r}: choose one of '
                             f'{", ".join(_INITIAL_EFFORT)}')
        return config, {'control_rate': rate, 'initial_effort': values['initial_effort']}

    def _on_set_parameters(self, params) -> SetParametersResult:
        values = {name: self.get_parameter(name).value for name in _PARAMETERS}
        for p in params:
            if p.name in values:
                values[p.name] = p.value
        try:
            config, extra = self._build(values)
        except (ValueError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        # One assignment each: the next control step sees either all old or all new values.
        self._core.config = config
        self._config = config
        self._period = 1.0 / extra['control_rate']
        self._initial_effort = extra['initial_effort']
        if any(p.name.startswith('trajectory.') for p in params) and self._profile is not None:
            self.get_logger().info('trajectory changed: applies at the next activation')
        return SetParametersResult(successful=True)

    # -- control path -----------------------------------------------------------------------

    def _map(self, msg: JointState) -> bool:
        """Copy the positions of our joints from ``msg`` into self._q; False if impossible."""
        if msg.name != self._index_names:
            try:
                self._index = np.array([msg.name.index(j) for j in self._config.joints])
            except ValueError:
                self._reject(f'joint_states lacks one of {list(self._config.joints)}: '
                             f'got {list(msg.name)}')
                return False
            self._index_names = list(msg.name)
        if len(msg.position) != len(msg.name):
            self._reject(f'joint_states has {len(msg.name)} names but '
                         f'{len(msg.position)} positions')
            return False
        np.take(msg.position, self._index, out=self._q)
        if not np.isfinite(self._q).all():
            self._reject('joint_states has a non-finite position')
            return False
        return True

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        self.get_logger().warn(f'state rejected: {reason}', throttle_duration_sec=1.0)

    def _on_joint_state(self, msg: JointState) -> None:
        t = _stamp_seconds(msg.header.stamp)
        if self._t_last is not None:
            if t == self._t_last:
                # The same sample again: a lockstep simulator re-sends when our answer was
                # lost. Answer again with the same command; the state is not processed twice.
                self._cmd_pub.publish(self._cmd)
                return
            if t < self._t_last:
                self._reject(f'stamp went backwards by {self._t_last - t:.6f} s')
                return
            if t - self._t_last < 0.9 * self._period:
                return  # decimate a faster stream to the control rate
        wall = time.perf_counter()
        if not self._map(msg):
            return
        if not self._active:
            self._activate(msg, t)
            dt = self._period
        else:
            dt = t - self._t_last
        self._profile.sample(t - self._t0, self._q_d, self._dq_d, self._ddq_d)
        effort = self._core.step(self._q, dt, self._q_d, self._dq_d, self._ddq_d)
        status = ControllerState.STATUS_RUNNING
        reason = ''
        if not np.isfinite(effort).all():  # defensive: never send a non-finite torque
            effort = np.zeros_like(effort)
            status = ControllerState.STATUS_FAULT
            reason = 'non-finite torque computed: zero torque sent, re-activating'
            self.get_logger().error(reason, throttle_duration_sec=1.0)
            self._active = False
        self._t_last = t
        self._cmd.data = effort
        compute_time = time.perf_counter() - wall  # input check to command ready, no DDS
        self._cmd_pub.publish(self._cmd)
        self.steps += 1
        self._publish_state(msg, dt, status, reason, compute_time)

    def _activate(self, msg: JointState, t: float) -> None:
        tau0 = None
        if self._initial_effort == 'joint_state' and len(msg.effort) == len(msg.name):
            effort = np.take(msg.effort, self._index)
            if np.isfinite(effort).all():
                tau0 = np.clip(effort, np.negative(self._config.effort_limits),
                               self._config.effort_limits)
        self._core.reset(self._q, tau0)
        self._profile = QuinticProfile(self._config.trajectory, self._q)
        self._t0 = t
        self._active = True
        self.get_logger().info(
            f'activated at t={t:.3f} s, q0={np.round(np.degrees(self._q), 4).tolist()} deg, '
            f'tau(t-L) seeded from {"joint_states effort" if tau0 is not None else "zero"}')

    def _publish_state(self, msg: JointState, dt: float, status: int, reason: str,
                       compute_time: float) -> None:
        core = self._core
        st = self._state
        st.header.stamp = msg.header.stamp
        st.law = self._config.law
        st.status = status
        st.status_reason = reason
        st.position_desired = self._q_d
        st.velocity_desired = self._dq_d
        st.acceleration_desired = self._ddq_d
        st.position_measured = self._q
        st.position_error = core.e
        st.velocity_error = core.de
        st.sliding_variable = core.s
        st.tde_estimate = core.tde
        st.injection = core.injection
        st.compensator = core.compensator
        st.effort_unsaturated = core.effort_unsaturated
        st.effort = self._cmd.data
        st.saturated = core.saturated.tolist()
        st.sample_interval = dt
        st.compute_time = compute_time
        self._state_pub.publish(st)


def main(args=None) -> int:
    """Run the controller node until shut down; return the exit code."""
    # Without rclpy's SIGINT handler, Ctrl-C raises KeyboardInterrupt in spin() and the node
    # is destroyed while its context is still valid (no rosout errors at shutdown).
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = 0
    try:
        node = TdeFuzzyControllerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:  # a bad parameter: one clear line, not a traceback
        rclpy.logging.get_logger('tde_fuzzy_controller').fatal(f'cannot start: {err}')
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
