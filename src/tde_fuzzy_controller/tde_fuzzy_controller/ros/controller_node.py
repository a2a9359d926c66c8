"""
ROS 2 node ``tde_fuzzy_controller``: JointState in, effort commands out, at 500 Hz.

The node only converts messages and parameters to calls of the ROS-free core
(:mod:`.laws`, :mod:`.trajectory`, :mod:`tde_fuzzy_controller.fuzzy`) and back; the FIS's
parameters are handled by :mod:`.fis_parameters`. Each JointState that is new and at least one
control period after the last one processed triggers one control step; a faster stream is
decimated. The step is event-driven, so in lockstep with the simulator the loop runs
as fast as the two processes can answer each other.

Threads: like ros2_control's controller manager, the control path runs apart from parameter
handling. The node ``tde_fuzzy_controller`` owns the parameters; its subscriptions and
publishers live on a companion node ``tde_fuzzy_controller_control``, spun by its own executor
in its own thread. A parameter change is validated and its FIS tables are built in the
parameter thread while the control thread goes on with the old settings; the new settings are
then swapped in as one object, which the next control step picks up.

Input supervision (:mod:`.supervisor`, where the checks are listed): every JointState is
checked (names, lengths, stamps, finite and physically possible positions). A rejected one
is answered by HOLDING the last valid torque, for at most ``hold_steps`` in a row; then the
controller is in FAULT: it publishes the safe torque (``fault_effort``: zero, or the last
valid torque), status FAULT with the reason in ``~/state``, and logs the reason (throttled).
A held sample is reported with status HOLDING (its law step did not run), with a reason
starting "holding the last valid torque (k/hold_steps)"; the controller stays active through
a hold.
A watchdog timer of the control node (100 Hz) enters FAULT when no valid state came for
``state_timeout`` s of wall time and repeats the safe torque while none arrives. FAULT ends
with ``auto_recover`` after ``recovery_samples`` consistent samples, or by the ``~/reset``
service (std_srvs/Trigger; the request is handed to the control thread, which re-activates
at the next valid sample). Before the first valid sample nothing is commanded.

Re-activation is the first activation again: the law is reset with tau(t-L) seeded from the
JointState effort (``initial_effort: joint_state``, if present and finite; else the last
published torque; ``initial_effort: zero``: zero), and the reference restarts at rest from
the current position; the history starts at the reported velocity (at rest if none). Bound:
for the TDE laws the first torque after it equals the seed for an arm at rest (e = de = 0,
ddq(t-L) = 0, s = 0) and seed - Mbar KD dq0 for one moving at dq0, so the command jumps by
at most |seed - last published torque| + Mbar KD |dq0|; pid starts from the seed too
(within its i_clamp), ctc from its model's holding torque.

The reference: ``reference: hold`` (the default) holds the activation position and takes
motions from ``~/joint_trajectory`` (trajectory_msgs/JointTrajectory) and the
``~/follow_joint_trajectory`` action (:mod:`.trajectory_action`), both handled on the control
thread between two steps, planned from the last step's desired state
(:mod:`~tde_fuzzy_controller.core.joint_trajectory`); ``paper_protocol`` runs the built-in
test (:mod:`~tde_fuzzy_controller.core.trajectory`).

Output: every published torque is finite and within ``effort_limits``: the command is clipped
into the message as the last operation before publishing, and a non-finite torque of the
law is never sent (FAULT instead).
"""

from __future__ import annotations

import array
import math
import sys
import threading
import time

import numpy as np
from tde_ros_utils.ros_parameters import declare_parameters
from tde_ros_utils.spin import make_executor, run_node
from tde_ros_utils.time_msgs import nanoseconds as _ns
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from tde_msgs.msg import ControllerState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from tde_fuzzy_controller.core.joint_trajectory import (ErrorCode, JointTrajectory, NS, plan,
                                                        TrajectoryError, TrajectoryPoint)
from tde_fuzzy_controller.core.laws import TdeController
from tde_fuzzy_controller.core.signals import clip_ufunc
from tde_fuzzy_controller.ros.fis_parameters import (declare_fis_parameters, FIS_FILE,
                                                     file_values, mirror_fis_file)
from tde_fuzzy_controller.ros.parameters import build_settings, PARAMETERS, SCHEMA, Settings
from tde_fuzzy_controller.core.supervisor import RUNNING, Supervisor, Verdict, WATCHDOG_PERIOD
from tde_fuzzy_controller.core.trajectory import QuinticProfile
from tde_fuzzy_controller.fuzzy.build_process import FisBuildProcess
from tde_fuzzy_controller.ros.trajectory_action import action_type, TrajectoryActionServer

__all__ = ['TdeFuzzyControllerNode', 'main']


#: s of wall time: a repeated stamp is answered again only this long after our last answer.
REPEAT_GUARD = 0.2

#: The per-joint float fields of ~/state, in the order _publish_state writes them.
_STATE_FIELDS = ('position_desired', 'velocity_desired', 'acceleration_desired',
                 'position_measured', 'position_error', 'velocity_error', 'sliding_variable',
                 'tde_estimate', 'injection', 'compensator', 'effort_unsaturated')


class TdeFuzzyControllerNode(Node):
    """Thin ROS wrapper around :class:`~tde_fuzzy_controller.core.laws.TdeController`."""

    def __init__(self, *, spin_control: bool = True, **kwargs):
        # ``spin_control`` False: no executor and thread of our own for the control path;
        # whoever composes this node with others adds :attr:`control_node` to theirs.
        super().__init__('tde_fuzzy_controller', **kwargs)
        declare_parameters(self, SCHEMA, PARAMETERS)
        declare_fis_parameters(self)
        self._settings: Settings = build_settings(self._values())  # raises on a bad YAML
        # A changed FIS is built in a helper process (started at the first change).
        self._fis_builder = FisBuildProcess() if \
            self.get_parameter('fis_build_process').value else None
        action = action_type(self.get_parameter('action_type').value)   # raises if absent
        config = self._settings.config
        self._tde = TdeController(self._settings.setup)
        # The controller that runs: the TDE controller, or a baseline (law pid or ctc).
        self._core = self._settings.baseline or self._tde
        self._profile: QuinticProfile | None = None      # reference paper_protocol
        self._trajectory: JointTrajectory | None = None   # reference hold (and trajectories)
        self._t_ns = 0                # stamp of the last valid step, integer ns
        self.trajectories_accepted = 0
        self.trajectories_rejected = 0
        self.last_trajectory_error = ''
        n = config.n
        self._sup = Supervisor(config.joints)   # input checks, hold, FAULT, watchdog
        self._q = self._sup.q
        self._q_d = np.zeros(n)
        self._dq_d = np.zeros(n)
        self._ddq_d = np.zeros(n)
        self._stamp = None            # stamp of the last joint state received
        self._switched = False
        self.steps = 0
        self.activations = 0
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # Re-arm by hand; runs in the parameter thread, hands a request to the control thread.
        self._reset_srv = self.create_service(Trigger, '~/reset', self._on_reset)

        # The control path: its own node, executor and thread.
        # A node-name remap of the process (`ros2 run ... -r __node:=x`, or a launch file's
        # `name=`) applies to every node in it; this local one, which rcl applies first,
        # keeps the companion's own name (x_control) instead of a second node named x.
        control_name = f'{self.get_name()}_control'
        self._control = rclpy.create_node(control_name, namespace=self.get_namespace(),
                                          context=self.context,
                                          start_parameter_services=False,
                                          cli_args=['--ros-args', '-r',
                                                    f'__node:={control_name}'])
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # Its depth can be raised at start-up (qos_overrides./effort_controller/commands.
        # publisher.depth, read by the control node, like the state's below): a lockstep
        # recorder more than `depth` commands behind loses them (the harness sets 5000).
        self._cmd_pub = self._control.create_publisher(
            Float64MultiArray, 'effort_controller/commands', qos,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        # Diagnostics keep their last 100 messages for late-joining readers (a recorder). A
        # reader that falls further behind loses messages, so the depth can be raised at
        # start-up with the standard qos_overrides./tde_fuzzy_controller/state.publisher.depth
        # (the experiment harness does, in lockstep, where nothing waits for its reader).
        self._state_pub = self._control.create_publisher(
            ControllerState, f'{self.get_fully_qualified_name()}/state',
            QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL),
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        self._sub = self._control.create_subscription(
            JointState, 'joint_states', self._on_joint_state, qos)
        # Trajectories are taken on the control thread, between two steps, so that each
        # starts from the desired state of the last step (no lock, no race).
        self._traj_sub = self._control.create_subscription(
            JointTrajectoryMsg, f'{self.get_fully_qualified_name()}/joint_trajectory',
            self._on_trajectory, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        # The action too runs on the control thread: a goal is planned between two steps.
        self._action = TrajectoryActionServer(
            self._control, action, f'{self.get_fully_qualified_name()}/follow_joint_trajectory',
            config.joints, plan=self._plan, refused=self._refused, start=self._start_trajectory,
            hold_desired=self._hold_desired,
            defaults=lambda: (self._settings.tolerances, self._settings.feedback_period_ns))
        # The command of a control step is clipped straight into the message's own buffer
        # (cheaper than the data setter); it holds the last valid torque while holding.
        self._cmd = Float64MultiArray()
        self._cmd.data = [0.0] * n
        self._cmd_view = np.frombuffer(self._cmd.data, dtype=np.float64)
        self._zero_cmd = Float64MultiArray()
        self._zero_cmd.data = [0.0] * n
        self._last_cmd: Float64MultiArray | None = None   # the message published last
        self._last_cmd_wall = -math.inf   # perf_counter time of that publication
        self._state = ControllerState()
        self._state.joint_names = list(config.joints)
        # The state's per-joint arrays are written in place, as the command (a tenth of the
        # cost of the field setters on numpy arrays, measured), in _STATE_FIELDS' order.
        self._state_views = []
        for name in _STATE_FIELDS:
            setattr(self._state, name, array.array('d', bytes(8 * n)))
            self._state_views.append(np.frombuffer(getattr(self._state, name),
                                                   dtype=np.float64))
        self._watchdog = self._control.create_timer(WATCHDOG_PERIOD, self._on_watchdog)
        self._executor = None
        self._thread = None
        self._spinning = spin_control
        if spin_control:
            self._executor = make_executor(self.get_parameter('executor').value, self.context)
            self._executor.add_node(self._control)
            self._thread = threading.Thread(target=self._spin_control, name='control',
                                            daemon=True)
            self._thread.start()
        self.get_logger().info(
            f'law={config.law} joints={list(config.joints)} rate={1.0 / self._settings.period} '
            f'Hz, action {self._action.type_name}; waiting for joint_states')

    def _spin_control(self) -> None:
        # spin_once in a loop: rclpy 7.1's EventsExecutor.spin() dispatched nothing here
        # (measured); the bounded wait lets destroy_node() stop the thread.
        try:
            while self._spinning and self.context.ok():
                self._executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass

    @property
    def control_node(self) -> Node:
        """Return the companion node of the control path (to spin it, ``spin_control`` off)."""
        return self._control

    def destroy_node(self):
        """Stop the control thread, then destroy both nodes."""
        self._spinning = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._action.destroy()
        if self._executor is not None:   # else the composer's: it has stopped spinning
            self._executor.shutdown()
        self._control.destroy_node()
        close = getattr(self._settings.baseline, 'close', None)
        if close is not None:
            close()
        if self._fis_builder is not None:
            self._fis_builder.close()
        return super().destroy_node()

    # -- parameters -------------------------------------------------------------------------

    def _values(self, changes=()) -> dict:
        """Return the current parameter values, with ``changes`` applied."""
        values = {name: p.value for name, p in self._parameters.items()}
        for p in changes:
            values[p.name] = p.value
        return values

    def _on_set_parameters(self, params) -> SetParametersResult:
        values = self._values(params)
        changed = {p.name for p in params}
        try:
            if FIS_FILE in changed and values[FIS_FILE]:
                file = file_values(values[FIS_FILE], values)
                values.update(file)
                changed.update(file)
            # Only what changed is checked and rebuilt: this thread holds the interpreter
            # the control thread needs (README, Live tuning).
            settings = build_settings(values, self._settings, changed,
                                      self._fis_builder and self._fis_builder.build)
        except (ValueError, TypeError, OSError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._settings = settings  # one assignment; the control thread picks it up
        if any(p.name.startswith('trajectory.') or p.name == 'reference' for p in params) and \
                self._sup.mode == RUNNING:
            self.get_logger().info('reference changed: applies at the next activation')
        if any(p.name == FIS_FILE for p in params) and values[FIS_FILE]:
            mirror_fis_file(self, values)
        return SetParametersResult(successful=True)

    # -- control path -----------------------------------------------------------------------

    @property
    def rejected(self) -> int:
        """Return the number of joint states rejected so far."""
        return self._sup.rejected

    def _on_joint_state(self, msg: JointState) -> None:
        wall = time.perf_counter()   # steady: the watchdog's clock too
        settings = self._settings  # read once: one step, one consistent set of parameters
        if settings.setup is not self._tde.setup:
            self._tde.setup = settings.setup
        core = settings.baseline or self._tde
        if core is not self._core:
            # Another controller family: it starts from the current state and the last
            # torque; the reference goes on.
            self._core = core
            self._switched = True
        stamp = msg.header.stamp
        self._stamp = stamp
        # Integer ns (float seconds of a wall-clock stamp resolve 2.4e-7 s); _ns() inlined:
        # rclpy's fields are ints already.
        t = stamp.sec * NS + stamp.nanosec
        sup = self._sup
        verdict = sup.check(msg.name, msg.position, msg.velocity, msg.effort, t, wall,
                            settings.supervision, settings.period)
        if verdict == Verdict.STEP:
            if self._switched:
                self._core.reset(self._q, self._cmd_view.copy())
                self._switched = False
                self.get_logger().info(f'now running {settings.config.law}')
        elif verdict != Verdict.ACTIVATE:
            self._off_nominal(verdict, msg, wall, settings)
            return
        self._t_ns = t   # a valid step's stamp: the time trajectories start from
        if verdict == Verdict.ACTIVATE:
            self._activate(msg, t, settings)
        if self._trajectory is not None:
            self._trajectory.sample(self._t_ns, self._q_d, self._dq_d, self._ddq_d)
        else:
            self._profile.sample_ns(t, self._q_d, self._dq_d, self._ddq_d)
        dt = sup.dt
        effort = self._core.step(self._q, dt, self._q_d, self._dq_d, self._ddq_d)
        # Defensive: never send a non-finite torque (a loop over the list: ~0.2 us against
        # ~1.4 us for np.isfinite(effort).all() on 3 values, measured).
        if not all(map(math.isfinite, effort.tolist())):
            self._non_finite(wall, settings)
            return
        # The last operation before publishing: clip to the limits, into the message.
        clip_ufunc(effort, settings.setup.neg_limits, settings.setup.limits, out=self._cmd_view)
        compute_time = time.perf_counter() - wall  # input check to command ready, no DDS
        self._send(self._cmd, wall)
        self.steps += 1
        outcome = self._action.step(stamp, self._t_ns, self._q, self._q_d, self._dq_d,
                                    self._ddq_d, self._core)
        if outcome is not None and outcome.code in (ErrorCode.PATH_TOLERANCE_VIOLATED,
                                                    ErrorCode.GOAL_TOLERANCE_VIOLATED):
            # As JTC: a goal that left its tolerances stops where the arm is.
            self._trajectory = JointTrajectory.hold(self._t_ns, self._q)
        self._publish_state(stamp, dt, ControllerState.STATUS_RUNNING, '', compute_time,
                            settings.config.law, self._cmd)

    def _activate(self, msg: JointState, t: int, settings: Settings) -> None:
        """(Re-)activate: reset the law with the seed torque, restart the reference here."""
        tau0 = None
        source = 'zero'
        if settings.initial_effort == 'joint_state':
            effort = self._reported(msg.effort)
            if effort is not None:
                tau0 = np.clip(effort, settings.setup.neg_limits, settings.setup.limits)
                source = 'joint_states effort'
            if tau0 is None and self._last_cmd is not None:
                tau0 = np.array(self._last_cmd.data)
                source = 'the last published torque'
        # The reported velocity, if any, starts the history moving (a re-activation of a
        # moving arm must not see a phantom acceleration); none: the arm is taken at rest.
        self._core.reset(self._q, tau0, self._reported(msg.velocity), settings.period)
        self._action.preempt('the controller was re-activated (the reference restarts here)')
        if settings.reference == 'hold':
            self._trajectory = JointTrajectory.hold(self._t_ns, self._q)
            self._profile = None
        else:
            self._trajectory = None
            self._profile = QuinticProfile(settings.config.trajectory, self._q, t)
        self._switched = False
        what = 're-activated' if self.activations else 'activated'
        self.activations += 1
        self.get_logger().info(
            f'{what} at t={t / NS:.3f} s, q0={np.round(np.degrees(self._q), 4).tolist()} deg, '
            f'tau(t-L) seeded from {source}', throttle_duration_sec=1.0)

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        """Take a topic trajectory as a whole (it preempts a goal), or refuse it."""
        try:
            trajectory = self._plan(msg)
        except TrajectoryError as error:
            self._refused(error)   # the motion goes on
            return
        self._action.preempt('preempted by a trajectory on ~/joint_trajectory')
        self._start_trajectory(trajectory, f'trajectory of {len(msg.points)} points for '
                               f'{list(msg.joint_names)}')

    def _plan(self, msg: JointTrajectoryMsg) -> JointTrajectory:
        """Plan ``msg`` from the last step's desired state; TrajectoryError if refused."""
        settings = self._settings   # read once
        if settings.reference != 'hold':
            raise TrajectoryError(f'reference is {settings.reference}, not hold')
        if self._trajectory is None or self._sup.mode != RUNNING:
            raise TrajectoryError('not active (no valid joint state yet, or in FAULT)')
        points = [TrajectoryPoint(
            positions=p.positions, velocities=p.velocities, accelerations=p.accelerations,
            time_from_start_ns=_ns(p.time_from_start)) for p in msg.points]
        return plan(msg.joint_names, points, _ns(msg.header.stamp), self._t_ns,
                    self._q_d, self._dq_d, self._ddq_d, settings.trajectory_limits,
                    previous=self._trajectory)

    def _refused(self, error: TrajectoryError) -> None:
        self.trajectories_rejected += 1
        self.last_trajectory_error = str(error)
        self.get_logger().warn(f'trajectory refused: {error}')

    def _start_trajectory(self, trajectory: JointTrajectory, what: str) -> None:
        self._trajectory = trajectory
        self.trajectories_accepted += 1
        self.get_logger().info(f'{what} accepted', throttle_duration_sec=1.0)

    def _hold_desired(self) -> None:
        """Stop the reference at the current desired position (a canceled goal)."""
        self._trajectory = JointTrajectory.hold(self._t_ns, self._q_d)

    def _send(self, cmd: Float64MultiArray, when: float) -> None:
        """Publish ``cmd``; remember it and when (perf_counter) for the repeat guard."""
        self._cmd_pub.publish(cmd)
        self._last_cmd = cmd
        self._last_cmd_wall = when

    def _reported(self, values) -> np.ndarray | None:
        """Return a JointState array (effort, velocity) of our joints; None if absent/NaN."""
        if not len(values):   # the supervisor checked: one per name, or none
            return None
        out = np.take(values, self._sup.index)
        return out if np.isfinite(out).all() else None

    def _safe_cmd(self, settings: Settings) -> Float64MultiArray:
        """Return the command of FAULT: zeros, or the last valid torque (held)."""
        return self._zero_cmd if settings.supervision.fault_effort == 'zero' else self._cmd

    def _off_nominal(self, verdict: int, msg: JointState, wall: float,
                     settings: Settings) -> None:
        """Answer a joint state that is repeated, decimated, rejected, or comes in FAULT."""
        if verdict == Verdict.REPEAT:
            # The same sample again: a lockstep simulator re-sends when our answer was
            # lost. Answer again with the same command; the state is not processed twice.
            # A copy that arrives within REPEAT_GUARD of our answer is not such a re-send
            # (the simulator waits 1 s of silence first) but a queued duplicate, e.g. of the
            # re-sends a restarting controller finds waiting: a second answer to it would
            # step the simulator twice and delay every later command by one period.
            if self._last_cmd is not None and wall - self._last_cmd_wall >= REPEAT_GUARD:
                self._send(self._last_cmd, wall)
            return
        if verdict == Verdict.SKIP:
            return  # decimate a faster stream to the control rate
        sup = self._sup
        law = settings.config.law
        if verdict == Verdict.IGNORE:
            self.get_logger().warn(f'state rejected: {sup.reason}', throttle_duration_sec=1.0)
            self._publish_state(msg.header.stamp, 0.0, ControllerState.STATUS_WAITING,
                                sup.reason, time.perf_counter() - wall, law, None)
            return
        if verdict != Verdict.HOLD:
            self._fault(msg.header.stamp, sup.since_valid, time.perf_counter() - wall,
                        settings)
            return
        self.get_logger().warn(f'state rejected, {sup.reason}', throttle_duration_sec=1.0)
        cmd = self._cmd   # untouched since the last valid step: the last valid torque
        compute_time = time.perf_counter() - wall
        self._send(cmd, time.perf_counter())
        self._publish_state(msg.header.stamp, sup.since_valid, ControllerState.STATUS_HOLDING,
                            sup.reason, compute_time, law, cmd)

    def _fault(self, stamp, dt: float, compute_time: float, settings: Settings) -> None:
        """In FAULT: log the reason, send the safe torque, publish the FAULT state."""
        reason = self._sup.reason
        self.get_logger().error(reason, throttle_duration_sec=1.0)
        self._action.preempt(f'stopped by the input supervision: {reason}')
        cmd = self._safe_cmd(settings)
        self._send(cmd, time.perf_counter())
        self._publish_state(stamp, dt, ControllerState.STATUS_FAULT, reason, compute_time,
                            settings.config.law, cmd)

    def _non_finite(self, wall: float, settings: Settings) -> None:
        """Enter FAULT and send the safe torque: the law computed a non-finite torque."""
        self._sup.fail('non-finite torque computed', settings.supervision)
        self._fault(self._stamp, self._sup.dt, time.perf_counter() - wall, settings)

    def _on_watchdog(self) -> None:
        """Timer of the control thread: FAULT and the safe torque while no state arrives."""
        settings = self._settings
        if self._sup.watchdog(time.perf_counter(), settings.supervision):
            self._fault(self._stamp, 0.0, 0.0, settings)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response):
        """``~/reset``: clear FAULT, re-activate at the next valid sample (control thread)."""
        response.message = self._sup.request_rearm()
        response.success = True
        self.get_logger().info(f'reset: {response.message}')
        return response

    def _publish_state(self, stamp, dt: float, status: int, reason: str,
                       compute_time: float, law: str, cmd: Float64MultiArray | None) -> None:
        if not self._state_pub.get_subscription_count():
            return  # nobody listens: ~30 us of the lockstep step saved (README, Performance)
        core = self._core
        st = self._state
        if stamp is not None:
            st.header.stamp = stamp
        st.law = law
        st.status = status
        st.status_reason = reason
        for view, values in zip(self._state_views, (
                self._q_d, self._dq_d, self._ddq_d, self._q, core.e, core.de, core.s,
                core.tde, core.injection, core.compensator, core.effort_unsaturated)):
            view[:] = values
        st.effort = cmd.data if cmd is not None else []
        st.saturated = core.saturated.tolist()
        st.sample_interval = dt
        st.compute_time = compute_time
        st.trajectories_accepted = self.trajectories_accepted
        st.trajectories_rejected = self.trajectories_rejected
        st.last_trajectory_error = self.last_trajectory_error
        st.active_goal = self._action.active_goal
        self._state_pub.publish(st)


def main(args=None) -> int:
    """Run the controller node until shut down; return the exit code."""
    # The parameter node is spun here; the control path has its own executor and thread.
    # The EventsExecutor: a parameter change over the service then costs the control path
    # less interpreter time (fewer late commands in real time, README Live tuning).
    return run_node(TdeFuzzyControllerNode, 'tde_fuzzy_controller', 'events', args)


if __name__ == '__main__':
    sys.exit(main())
