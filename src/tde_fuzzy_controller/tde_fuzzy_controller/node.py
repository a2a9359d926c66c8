"""
ROS 2 node ``tde_fuzzy_controller``: JointState in, effort commands out, at 500 Hz.

The node only converts messages and parameters to calls of the ROS-free core
(:mod:`.laws`, :mod:`.trajectory`, :mod:`.fis`) and back. Each JointState that is new and at
least one control period after the last one processed triggers one control step; a faster
stream is decimated. The step is event-driven, so in lockstep with the simulator the loop runs
as fast as the two processes can answer each other.

Threads: like ros2_control's controller manager, the control path runs apart from parameter
handling. The node ``tde_fuzzy_controller`` owns the parameters; its subscriptions and
publishers live on a companion node ``tde_fuzzy_controller_control``, spun by its own executor
in its own thread. A parameter change is validated and its FIS tables are built in the
parameter thread while the control thread goes on with the old settings; the new settings are
then swapped in as one object, which the next control step picks up.
"""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from tde_msgs.msg import ControllerState

from .fis import FisConfig
from .fis_io import read_fis
from .laws import TdeController
from .parameters import build_settings, FIS_FILE, fis_parameters, PARAMETERS, Settings
from .trajectory import QuinticProfile

__all__ = ['TdeFuzzyControllerNode', 'main']


def _make_executor(kind: str, context):
    # Measured (README, Performance): the EventsExecutor takes about half the CPU per
    # lockstep step of the SingleThreadedExecutor in this process.
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def _stamp_seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class TdeFuzzyControllerNode(Node):
    """Thin ROS wrapper around :class:`~tde_fuzzy_controller.laws.TdeController`."""

    def __init__(self, **kwargs):
        super().__init__('tde_fuzzy_controller', **kwargs)
        for name, spec in PARAMETERS.items():
            self.declare_parameter(name, spec.default, ParameterDescriptor(
                description=spec.description, additional_constraints=spec.constraints,
                read_only=spec.read_only))
        self._declare_fis_parameters()
        self._settings: Settings = build_settings(self._values())  # raises on a bad YAML
        config = self._settings.config
        self._tde = TdeController(self._settings.setup)
        # The controller that runs: the TDE controller, or a baseline (law pid or ctc).
        self._core = self._settings.baseline or self._tde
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
        self._switched = False
        self.steps = 0
        self.rejected = 0
        self.add_on_set_parameters_callback(self._on_set_parameters)

        # The control path: its own node, executor and thread.
        self._control = rclpy.create_node(f'{self.get_name()}_control',
                                          namespace=self.get_namespace(),
                                          context=self.context,
                                          start_parameter_services=False)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._cmd_pub = self._control.create_publisher(
            Float64MultiArray, 'effort_controller/commands', qos)
        # Diagnostics keep their last 100 messages for late-joining readers (a recorder).
        self._state_pub = self._control.create_publisher(
            ControllerState, f'{self.get_fully_qualified_name()}/state',
            QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._sub = self._control.create_subscription(
            JointState, 'joint_states', self._on_joint_state, qos)
        self._cmd = Float64MultiArray()
        self._cmd.data = [0.0] * n
        self._state = ControllerState()
        self._state.joint_names = list(config.joints)
        self._executor = _make_executor(self.get_parameter('executor').value, self.context)
        self._executor.add_node(self._control)
        self._spinning = True
        self._thread = threading.Thread(target=self._spin_control, name='control',
                                        daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'law={config.law} joints={list(config.joints)} rate={1.0 / self._settings.period} '
            'Hz; waiting for joint_states')

    def _spin_control(self) -> None:
        # spin_once in a loop: rclpy 7.1's EventsExecutor.spin() dispatched nothing here
        # (measured); the bounded wait lets destroy_node() stop the thread.
        try:
            while self._spinning and self.context.ok():
                self._executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass

    def destroy_node(self):
        """Stop the control thread, then destroy both nodes."""
        self._spinning = False
        self._thread.join(timeout=2.0)
        self._executor.shutdown()
        self._control.destroy_node()
        close = getattr(self._settings.baseline, 'close', None)
        if close is not None:
            close()
        return super().destroy_node()

    # -- parameters -------------------------------------------------------------------------

    def _declare_fis_parameters(self) -> None:
        """
        Declare the ``fis.*`` parameters: the paper's FIS, or the file ``fis.file`` names.

        A file given at start-up defines the FIS, set names included, and wins over any
        ``fis.*`` value of the params YAML (logged).
        """
        path = self.declare_parameter(FIS_FILE, '', ParameterDescriptor(
            description='MATLAB .fis file to load into the fis.* parameters (at start-up, or '
                        'later with the same set names); empty: the parameters as given.'
        )).value
        fis = read_fis(path) if path else FisConfig.paper()
        paper_sets = fis_parameters(FisConfig.paper())
        for kind in ('input', 'output'):
            list_name = f'fis.{kind}_sets'
            value, description, read_only = fis_parameters(fis)[list_name]
            names = self.declare_parameter(list_name, value, ParameterDescriptor(
                description=description, read_only=read_only), ignore_override=bool(path)).value
            for set_name in names:
                name = f'fis.{kind}.{set_name}'
                known = fis_parameters(fis).get(name) or paper_sets.get(name)
                default = known[0] if known else Parameter.Type.DOUBLE_ARRAY
                self.declare_parameter(name, default, ParameterDescriptor(
                    description=f'{kind.capitalize()} set {set_name}: 3 points (triangle) or '
                                '4 (trapezoid).'), ignore_override=bool(path))
        for name, (value, description, read_only) in fis_parameters(fis).items():
            if not self.has_parameter(name):
                self.declare_parameter(name, value, ParameterDescriptor(
                    description=description, read_only=read_only), ignore_override=bool(path))
        if path:
            self.get_logger().info(f'FIS loaded from {path} (fis.* values of the YAML ignored)')

    def _values(self, changes=()) -> dict:
        """Return the current parameter values, with ``changes`` applied."""
        values = {name: p.value for name, p in self._parameters.items()}
        for p in changes:
            values[p.name] = p.value
        return values

    def _on_set_parameters(self, params) -> SetParametersResult:
        values = self._values(params)
        try:
            if any(p.name == FIS_FILE for p in params) and values[FIS_FILE]:
                values.update(self._file_values(values[FIS_FILE], values))
            settings = build_settings(values, self._settings)
        except (ValueError, TypeError, OSError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._settings = settings  # one assignment; the control thread picks it up
        if any(p.name.startswith('trajectory.') for p in params) and self._active:
            self.get_logger().info('trajectory changed: applies at the next activation')
        if any(p.name == FIS_FILE for p in params) and values[FIS_FILE]:
            self._mirror_fis_file(values)
        return SetParametersResult(successful=True)

    def _file_values(self, path: str, current: dict) -> dict:
        """Return the fis.* values of a .fis file whose sets match the running FIS."""
        from_file = {name: v[0] for name, v in fis_parameters(read_fis(path)).items()}
        for list_name in ('fis.input_sets', 'fis.output_sets'):
            if list(from_file[list_name]) != list(current[list_name]):
                raise ValueError(
                    f'{FIS_FILE}: {path} has {list_name} {list(from_file[list_name])}, the '
                    f'running FIS {list(current[list_name])}; set names are fixed at '
                    'start-up (restart the node with fis.file to change them)')
        return from_file

    def _mirror_fis_file(self, values: dict) -> None:
        """Show the loaded file's values in the fis.* parameters, once this call returns."""
        changed = [Parameter(name, value=values[name]) for name in values
                   if name.startswith('fis.') and name != FIS_FILE and
                   not name.endswith('_sets')]

        def mirror():
            timer.cancel()
            self.destroy_timer(timer)
            self.set_parameters(changed)
        timer = self.create_timer(0.001, mirror)

    # -- control path -----------------------------------------------------------------------

    def _map(self, msg: JointState) -> bool:
        """Copy the positions of our joints from ``msg`` into self._q; False if impossible."""
        if msg.name != self._index_names:
            try:
                self._index = np.array([msg.name.index(j) for j in self._core.config.joints])
            except ValueError:
                self._reject(f'joint_states lacks one of {list(self._core.config.joints)}: '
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
        settings = self._settings  # read once: one step, one consistent set of parameters
        if settings.setup is not self._tde.setup:
            self._tde.setup = settings.setup
        core = settings.baseline or self._tde
        if core is not self._core:
            # Another controller family: it starts from the current state and the last
            # torque; the reference goes on.
            self._core = core
            self._switched = True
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
            if t - self._t_last < 0.9 * settings.period:
                return  # decimate a faster stream to the control rate
        wall = time.perf_counter()
        if not self._map(msg):
            return
        if not self._active:
            self._activate(msg, t, settings)
            dt = settings.period
        else:
            dt = t - self._t_last
            if self._switched:
                self._core.reset(self._q, np.array(self._cmd.data))
                self.get_logger().info(f'now running {settings.config.law}')
        self._switched = False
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
        self._publish_state(msg, dt, status, reason, compute_time, settings.config.law)

    def _activate(self, msg: JointState, t: float, settings: Settings) -> None:
        tau0 = None
        if settings.initial_effort == 'joint_state' and len(msg.effort) == len(msg.name):
            effort = np.take(msg.effort, self._index)
            if np.isfinite(effort).all():
                tau0 = np.clip(effort, settings.setup.neg_limits, settings.setup.limits)
        self._core.reset(self._q, tau0)
        self._profile = QuinticProfile(settings.config.trajectory, self._q)
        self._t0 = t
        self._active = True
        self.get_logger().info(
            f'activated at t={t:.3f} s, q0={np.round(np.degrees(self._q), 4).tolist()} deg, '
            f'tau(t-L) seeded from {"joint_states effort" if tau0 is not None else "zero"}')

    def _publish_state(self, msg: JointState, dt: float, status: int, reason: str,
                       compute_time: float, law: str) -> None:
        if not self._state_pub.get_subscription_count():
            return  # nobody listens: ~30 us of the lockstep step saved (README, Performance)
        core = self._core
        st = self._state
        st.header.stamp = msg.header.stamp
        st.law = law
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
    # Fast DDS publishes from the calling thread: one thread hand-off less per command
    # (measured, README Performance); an exported RMW_FASTRTPS_PUBLICATION_MODE wins.
    os.environ.setdefault('RMW_FASTRTPS_PUBLICATION_MODE', 'SYNCHRONOUS')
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
