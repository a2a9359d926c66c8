"""
ROS 2 node ``puma_sim``: the simulated AT2 arm, standing in for the hardware driver.

It publishes what the robot would measure, /joint_states (quantized positions, a velocity
differenced from them, the applied effort), and applies /effort_controller/commands with a
zero-order hold over the physics substeps of each control period. The true state goes to
/puma_sim/ground_truth only, for diagnostics and experiments.

Modes
-----
lockstep (default)
    After publishing state k the simulator waits for a command and steps only when one
    arrives, so the closed loop runs as fast as both processes allow and every run is
    identical. Simulated time is published on /clock. If no command arrives within
    ``lockstep_resend_timeout`` s of wall time (a lost message or a restarted controller), the
    state is published again, unchanged, and the resend is counted and logged.
realtime
    Paced by the wall clock at ``rate`` Hz, like hardware: each period applies the newest
    command; when none has arrived for ``command_timeout`` s the torque is zero (counted,
    logged). ``~/timing`` reports, once per ``timing_period``, the latency from each state
    to its command, the states whose command came too late for the next step, and the
    publish intervals (tde_msgs/RealtimeTiming; the ``bench`` executable reads it).

Before the first command the arm is held at rest by a brake (``hold_at_start``), and the
effort it reports is the torque that holds it there (gravity), as a robot that a previous
controller held would report; the controller can seed its time-delay estimate with it.

Reset (``~/reset``): the arm is put at rest at the requested positions, braked again, and
simulated time goes on (it never runs backwards, so stamps and /clock stay monotonic). In
lockstep the reset takes effect at the next step boundary, when the command answering the
current state arrives (or at the re-send timeout), so that every command still answers the
state it was computed from.

Pause (lockstep only): the simulator stops at a step boundary, with state k computed but not
yet published, until ``~/resume`` is called; simulated time stands still meanwhile, and
/puma_sim/paused (std_msgs/Bool, transient local) says so. ``pause_at`` (settable while
running) pauses before the first state stamped at or after that time, exactly, which makes a
test's or an experiment's intervention (a payload change, a reset, a controller restart)
deterministic; ``~/pause`` pauses at the next boundary, for interactive use. While paused, a
payload change takes effect at the held state's step, a reset replaces the held state (same
stamp), commands are ignored (they answer nothing) and nothing is re-sent. A pause longer
than the controller's ``state_timeout`` trips its watchdog (it recovers on resume).

Every decision above (when to step, publish, re-send, pause, apply a reset, and in real time
which torque a period gets) is :class:`~puma_sim_bridge.stepper.Stepper`'s, ROS-free and
unit-tested; this node turns its answers into model steps, publishes and responses.
"""

from __future__ import annotations

import math
import sys
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray, String
from std_srvs.srv import Trigger
from tde_msgs.msg import GroundTruth, RealtimeTiming
from tde_msgs.srv import ResetSimulation

from puma_sim_bridge.model import RobotParams
from puma_sim_bridge.robots import robot_defaults, robot_from_parameters, ROBOT_PARAMETERS
from puma_sim_bridge.stepper import Do, Pacer, Refused, Stepper, TimingWindow
from tde_ros_utils.parameter_schema import load_schema
from tde_ros_utils.ros_parameters import declare_parameters, descriptor
from tde_ros_utils.spin import run_node

__all__ = ['PumaSimNode', 'main']

#: Every parameter of the node: the robot's (RobotParams) and the node's own.
_SCHEMA = load_schema('puma_sim_bridge', 'simulator_parameters.yaml')


class PumaSimNode(Node):
    """Simulator node around :class:`~puma_sim_bridge.model.PumaModel` of one robot."""

    def __init__(self, **kwargs):
        super().__init__('puma_sim', **kwargs)
        # The robot comes first: its robot YAML gives the defaults of the per-joint values.
        p = declare_parameters(self, _SCHEMA, [k for k in _SCHEMA.parameters
                                               if k not in ROBOT_PARAMETERS])
        _SCHEMA.validate(p, strict=False)
        defaults = robot_defaults(p['robot'])
        for name in ROBOT_PARAMETERS:
            spec = _SCHEMA.parameters[name]
            if name in defaults:
                value = defaults[name]
                if spec.type == 'double_array':
                    value = [float(x) for x in value]
                elif spec.type == 'double' and not isinstance(value, list):
                    value = float(value)
            elif spec.dynamic_typing:
                value = spec.default
            else:  # a bare URDF: no value unless given
                value = Parameter.Type.DOUBLE_ARRAY if spec.type == 'double_array' else \
                    Parameter.Type.DOUBLE
            p[name] = self.declare_parameter(name, value, descriptor(spec)).value
        given = {k: v for k, v in p.items() if k in ROBOT_PARAMETERS and v is not None}
        # The schema checks each value; the robot (RobotParams) its cross-field rules and a
        # per-joint stribeck_velocity (a list, which the schema's double does not describe).
        _SCHEMA.validate({k: v for k, v in given.items() if not (
            k == 'stribeck_velocity' and isinstance(v, (list, tuple)))}, strict=False)
        # The actuator's options (all off unless set), the physics step, gravity and the
        # friction switch are the simulator's settings, not a robot's: taken as they are.
        robot = robot_from_parameters(p)
        params = robot.params()
        self.robot = robot
        self.executor_kind = p['executor']
        self._period = 1.0 / p['rate']
        self._n_sub = round(self._period / params.substep)
        if self._n_sub < 1 or abs(self._n_sub * params.substep - self._period) > 1e-12:
            raise ValueError(f'substep = {params.substep} s does not divide the control '
                             f'period {self._period} s')
        self._mode = p['mode']
        self._m_bar = tuple(float(x) for x in robot.values['m_bar'])
        self._initial = tuple(float(x) for x in robot.values['initial_positions'])
        self._command_timeout = float(p['command_timeout'])
        self._timing_period = float(p['timing_period'])
        self._resend_timeout = float(p['lockstep_resend_timeout'])
        self._hold_at_start = bool(p['hold_at_start'])

        self._model = robot.model(params)
        self._names = list(self._model.joint_names)
        n = len(self._names)
        # Model and stepper are used by one thread at a time (executor, real-time thread).
        self._lock = threading.Lock()
        self._tau = np.zeros(n)
        #: When to step, publish, pause, reset: the node only carries out its answers.
        self.stepper = Stepper(n, round(self._period * 1e9), lockstep=self._mode == 'lockstep',
                               resend_timeout=self._resend_timeout,
                               first_resend_timeout=float(p['lockstep_first_resend_timeout']),
                               command_timeout=self._command_timeout,
                               hold_at_start=self._hold_at_start, pause_at=p['pause_at'])
        self._model.reset(self._initial)
        self._q_meas_prev = self._model.measured_position()

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # The depths of /joint_states and /clock can be raised at start-up
        # (qos_overrides./joint_states.publisher.depth): in lockstep a recorder more than
        # `depth` messages behind loses them (the experiment harness sets 5000 there).
        self._js_pub = self.create_publisher(
            JointState, 'joint_states', qos,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        # As robot_state_publisher does: latched for viewers and tools that join later.
        self._description_pub = self.create_publisher(
            String, '/robot_description',
            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._description_pub.publish(String(data=robot.description))
        self._clock_pub = self.create_publisher(
            Clock, '/clock', QoSProfile(depth=10),
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        # Diagnostics keep their last 100 messages for late-joining readers (a recorder).
        diagnostics = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        # Its depth can be raised with qos_overrides./puma_sim/ground_truth.publisher.depth: a
        # reader more than `depth` messages behind loses them (lockstep runs do not wait).
        self._gt_pub = self.create_publisher(
            GroundTruth, '~/ground_truth', diagnostics,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        self._timing_pub = self.create_publisher(RealtimeTiming, '~/timing', diagnostics)
        self._timing = TimingWindow(time.monotonic_ns())
        self._cmd_sub = self.create_subscription(
            Float64MultiArray, 'effort_controller/commands', self._on_command, qos)
        self.create_service(ResetSimulation, '~/reset', self._on_reset)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._started = threading.Event()
        if p['autostart']:
            self._started.set()
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/resume', self._on_resume)
        self._paused_pub = self.create_publisher(
            Bool, '~/paused', QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._paused_pub.publish(Bool(data=False))
        self._js = JointState()
        self._js.name = self._names
        self._gt = GroundTruth()
        self._gt.joint_names = self._names
        self._clock_msg = Clock()
        self._running = True
        if self._mode == 'lockstep':
            self._timer = self.create_timer(0.05, self._lockstep_watch)
            self._thread = None
        else:
            self._thread = threading.Thread(target=self._realtime_loop, daemon=True)
            self._thread.start()
        self.get_logger().info(
            f'{self._mode} mode, {p["rate"]} Hz, {self._n_sub} substeps of {params.substep} s, '
            f'payload {self._model.payload_mass} kg, friction '
            f'{"on" if params.friction_enabled else "off"}' + _actuator_text(params))

    # -- counters (the stepper's) ----------------------------------------------------------

    @property
    def steps(self) -> int:
        """Return the steps taken (a reset in place of a step included)."""
        return self.stepper.k

    @property
    def rejected(self) -> int:
        """Return the invalid commands (wrong length, non-finite), never applied."""
        return self.stepper.rejected

    @property
    def timeouts(self) -> int:
        """Return the real-time periods of zero torque (no fresh command)."""
        return self.stepper.timeouts

    @property
    def resends(self) -> int:
        """Return the lockstep re-sends of a state nobody answered."""
        return self.stepper.resends

    @property
    def pauses(self) -> int:
        """Return the pauses so far."""
        return self.stepper.pauses

    @property
    def ignored(self) -> int:
        """Return the commands that came while paused (they answer nothing)."""
        return self.stepper.ignored

    # -- state ------------------------------------------------------------------------------

    def _apply_reset(self, q0, payload) -> None:
        """
        Put the arm at rest at ``q0``; the caller holds the lock.

        The stepper, which said to reset, has put the brake on and counted the step (a reset
        in place of a step) or not.
        """
        self._model.reset(q0, payload)
        self._q_meas_prev = self._model.measured_position()
        self._tau = np.zeros(len(self._names))

    def _sim_time(self) -> tuple[int, int]:
        ns = self.stepper.stamp_ns
        return ns // 1_000_000_000, ns % 1_000_000_000

    def _publish_or_pause(self, do: int) -> None:
        """Do the boundary's PUBLISH or PAUSE; the caller holds the lock."""
        if do == Do.PUBLISH:
            self._publish()
            return
        self._paused_pub.publish(Bool(data=True))
        self.get_logger().info(f'paused at t = {self.stepper.stamp_ns * 1e-9:.6f} s (step '
                               f'{self.stepper.k}); call ~/resume to go on')

    def _publish(self) -> None:
        """Publish joint state, clock and ground truth of the current step."""
        m = self._model
        q_meas = m.measured_position()
        velocity = (q_meas - self._q_meas_prev) / self._period if self.stepper.k > 0 else \
            np.zeros_like(q_meas)
        effort = m.bias_torque() if self.stepper.held else m.applied_torque()
        sec, nanosec = self._sim_time()
        # /clock and the ground truth only while somebody listens: each publish costs
        # ~25 us of the ~0.4 ms lockstep round trip (README, Performance).
        if self._clock_pub.get_subscription_count():
            self._clock_msg.clock.sec = sec
            self._clock_msg.clock.nanosec = nanosec
            self._clock_pub.publish(self._clock_msg)
        js = self._js
        js.header.stamp.sec = sec
        js.header.stamp.nanosec = nanosec
        js.position = q_meas
        js.velocity = velocity
        js.effort = effort
        self._js_pub.publish(js)
        if not self._gt_pub.get_subscription_count():
            return
        gt = self._gt
        gt.header.stamp = js.header.stamp
        gt.position = m.true_position()
        gt.velocity = m.true_velocity()
        gt.motor_position = m.motor_position()
        gt.motor_velocity = m.motor_velocity()
        gt.friction_torque = m.friction_torque()
        gt.applied_effort = effort
        gt.payload_mass = float(m.payload_mass)
        gt.stability_measure = float(m.stability_measure(self._m_bar))
        self._gt_pub.publish(gt)

    def _advance(self, tau: np.ndarray | None) -> None:
        """
        Step the model one control period with a zero-order hold of ``tau``.

        ``tau`` None: the brake holds the arm while the period passes (the stepper said
        BRAKED). The stepper has counted the step already.
        """
        m = self._model
        self._q_meas_prev = m.measured_position()
        if tau is not None:
            m.advance(tau, self._n_sub)

    # -- commands ---------------------------------------------------------------------------

    def _on_command(self, msg: Float64MultiArray) -> None:
        with self._lock:  # in real time the time is read inside: no state goes out between
            if not self._running:
                return
            stepper = self.stepper
            tau = stepper.accept(msg.data)
            if tau is None:
                self.get_logger().warn(f'command rejected ({stepper.reason}); not applied',
                                       throttle_duration_sec=1.0)
                return
            now = time.monotonic_ns()
            do = stepper.command(now, tau)
            if do == Do.STEP:
                self._tau = tau
                self._advance(tau)
            elif do == Do.RESET_STEP:
                self._apply_reset(*stepper.take_reset())
            elif do == Do.TAKE:
                self._tau = tau   # real time: the next period applies it
                self._timing.on_command(now)
                return
            else:  # IGNORE: while paused, or the answer to a re-sent or replaced state
                self.get_logger().warn(f'command answers no state out: ignored '
                                       f'({stepper.ignored} so far)', throttle_duration_sec=1.0)
                return
            self._publish_or_pause(stepper.boundary())

    def _lockstep_watch(self) -> None:
        with self._lock:
            # The first state goes out once started, somebody listens and somebody commands.
            ready = self._started.is_set() and self._js_pub.get_subscription_count() > 0 and \
                self._cmd_sub.get_publisher_count() > 0
            do = self.stepper.watch(time.monotonic_ns(), ready)
            if do == Do.RESET_STEP:   # nobody answers the state before the reset: reset now
                self._apply_reset(*self.stepper.take_reset())
                self._publish_or_pause(self.stepper.boundary())
            elif do == Do.RESEND:
                self.get_logger().warn(
                    f'no command for {self._resend_timeout} s at step {self.stepper.k}: '
                    f're-sending the state (resend {self.stepper.resends})',
                    throttle_duration_sec=5.0)
                self._publish()
            elif do != Do.NOTHING:    # the first state: PUBLISH or PAUSE
                self._publish_or_pause(do)

    def _on_start(self, request, response):
        response.success = not self._started.is_set()
        response.message = 'started' if response.success else 'already running'
        self._started.set()
        return response

    def _on_pause(self, request, response):
        with self._lock:
            try:
                response.message = self.stepper.pause()
                response.success = True
            except Refused as e:
                response.success = False
                response.message = str(e)
        return response

    def _on_resume(self, request, response):
        with self._lock:
            try:
                response.message = self.stepper.resume(time.monotonic_ns())
            except Refused as e:
                response.success = False
                response.message = str(e)
                return response
            self._paused_pub.publish(Bool(data=False))
            self._publish()
            response.success = True
        self.get_logger().info(response.message)
        return response

    def _realtime_loop(self) -> None:
        while not self._started.wait(0.1):
            if not (self._running and self.context.ok()):
                return
        timing = self._timing
        pacer = Pacer(round(self._period * 1e9), self._timing_period * 1e9, time.monotonic_ns())
        while self._running and self.context.ok():
            with self._lock:
                self._publish()
                timing.on_publish(time.monotonic_ns())
            now = time.monotonic_ns()
            if pacer.published(now):
                self._publish_timing(now, pacer.overruns)
            delay = pacer.delay(time.monotonic_ns())
            if delay:
                time.sleep(delay * 1e-9)
            with self._lock:
                timing.on_step()
                do = self.stepper.realtime_step(time.monotonic_ns())
                if do == Do.BRAKED:
                    self._advance(None)  # still braked, waiting for the first command
                    continue
                if do == Do.TIMEOUT:
                    self.get_logger().warn(
                        f'no command for {self._command_timeout} s: zero torque '
                        f'({self.stepper.timeouts} periods so far)', throttle_duration_sec=1.0)
                    self._tau = np.zeros(len(self._names))
                self._advance(self._tau)

    def _publish_timing(self, now: int, overruns: int) -> None:
        t = self._timing
        msg = RealtimeTiming()
        msg.header.stamp.sec, msg.header.stamp.nanosec = self._sim_time()
        msg.window = (now - t.window_start) * 1e-9
        msg.steps = self.steps
        msg.commands = t.commands
        msg.answered = t.answered
        msg.late = t.late
        msg.timeouts = self.timeouts
        msg.overruns = overruns
        msg.latency = t.latency
        msg.publish_interval = t.intervals
        self._timing_pub.publish(msg)
        t.new_window(now)

    def _on_set_parameters(self, params) -> SetParametersResult:
        # Types and ranges from the schema (use_sim_time is rclpy's, not ours).
        why = _SCHEMA.reason({p.name: p.value for p in params}, strict=False)
        if why:
            return SetParametersResult(successful=False, reason=why)
        for p in params:
            if p.name == 'pause_at':
                with self._lock:
                    try:
                        self.stepper.set_pause_at(p.value)
                    except ValueError as e:
                        return SetParametersResult(successful=False, reason=str(e))
                continue
            if p.name != 'payload_mass':
                continue  # read-only ones never get here once declared
            mass = float(p.value)
            if not hasattr(self, '_model'):
                continue  # the declaration itself: the model is built from it
            with self._lock:  # between two steps: the state is kept, only the mass changes
                try:
                    self._model.set_payload(mass)
                except ValueError as e:  # a compliant joint the substep cannot integrate
                    return SetParametersResult(successful=False, reason=str(e))
            self.get_logger().info(f'payload now {mass} kg (step {self.stepper.k})')
        return SetParametersResult(successful=True)

    # -- service ----------------------------------------------------------------------------

    def _on_reset(self, request, response):
        q0 = tuple(request.initial_positions) or self._initial
        payload = None if request.payload_mass < 0.0 else float(request.payload_mass)
        lower, upper = self._model.params.position_lower, self._model.params.position_upper
        if len(q0) != len(self._names) or not all(math.isfinite(x) for x in q0) or \
                not all(lo <= x <= hi for x, lo, hi in zip(q0, lower, upper)):
            response.success = False
            response.message = (f'initial_positions must be {len(self._names)} finite values '
                                f'inside the joint limits {list(zip(lower, upper))}')
            return response
        if payload is not None and not (math.isfinite(payload) and payload <= 10.0):
            response.success = False
            response.message = 'payload_mass must be finite, 0..10 kg (negative keeps it)'
            return response
        with self._lock:
            if self.stepper.request_reset((q0, payload)) == Do.RESET_LATER:
                when = 'at the next step'
            else:
                self._apply_reset(q0, payload)
                when = 'now (the held state, on resume)' if self.stepper.paused else 'now'
        mass = self._model.payload_mass if payload is None else payload
        response.success = True
        response.message = f'reset to {list(q0)} rad, payload {mass} kg, {when}'
        self.get_logger().info(response.message)
        return response

    def destroy_node(self):
        """Stop the real-time thread before the node goes away."""
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        self.get_logger().info(
            f'stopped after {self.steps} steps: {self.rejected} commands rejected, '
            f'{self.timeouts} timeouts, {self.resends} lockstep resends, {self.pauses} '
            f'pauses ({self.ignored} commands ignored while paused)')
        self._model.close()
        return super().destroy_node()


def _actuator_text(params: RobotParams) -> str:
    """Return the actuator's options that are on, for the start-up log line."""
    parts = []
    if params.current_loop_bandwidth > 0.0:
        parts.append(f'current loop {params.current_loop_bandwidth:g} Hz')
    if params.delay_substeps:
        parts.append(f'delay {params.delay_substeps} substeps')
    if params.compliant:
        parts.append(f'joints compliant (stiffness {list(params.joint_stiffness)} N m/rad, '
                     f'encoder on the {params.encoder_side} side)')
    if any(x > 0.0 for x in params.torque_noise + params.torque_ripple):
        parts.append('torque noise/ripple')
    if params.encoder_noise > 0.0:
        parts.append(f'encoder noise {params.encoder_noise:g} rad')
    return (', actuator: ' + ', '.join(parts)) if parts else ''


def main(args=None) -> int:
    """Run the simulator node until shut down; return the exit code."""
    # In real time the pacing runs in its own thread; the executor serves commands/services.
    return run_node(PumaSimNode, 'puma_sim', lambda node: node.executor_kind, args)


if __name__ == '__main__':
    sys.exit(main())
