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
"""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import Trigger
from tde_msgs.msg import GroundTruth, RealtimeTiming
from tde_msgs.srv import ResetSimulation

from puma_sim_bridge.model import PumaModel, RobotParams
from tde_ros_utils.parameter_schema import load_schema
from tde_ros_utils.ros_parameters import declare_parameters
from tde_ros_utils.spin import run_node

__all__ = ['PumaSimNode', 'main']

#: Every parameter of the node: the robot's (RobotParams) and the node's own.
_SCHEMA = load_schema('puma_sim_bridge', 'simulator_parameters.yaml')


class _TimingWindow:
    """
    Real-time bookkeeping: when each state went out and when its command came back.

    A command answers the newest state published before it (the controller answers each
    state once, in order); a state still unanswered when the next period starts is late.
    A late command that arrives after the next state went out is taken as that state's.
    """

    def __init__(self):
        self.commands = self.answered = self.late = self.overruns = 0
        self._t_pub = None       # wall time the newest state went out
        self._awaiting = False   # its command has not come yet
        self.window_start = time.monotonic()
        self.latency: list[float] = []
        self.intervals: list[float] = []

    def on_publish(self, now: float) -> None:
        if self._t_pub is not None:
            self.intervals.append(now - self._t_pub)
        self._t_pub = now
        self._awaiting = True

    def on_command(self, now: float) -> None:
        self.commands += 1
        if self._awaiting:
            self.latency.append(now - self._t_pub)
            self._awaiting = False

    def on_step(self) -> None:
        if self._t_pub is None or self.commands == 0:
            return  # nobody commands yet (braked at start): nothing can be late
        if self._awaiting:
            self.late += 1
        else:
            self.answered += 1

    def new_window(self, now: float) -> None:
        self.window_start = now
        self.latency = []
        self.intervals = []


class PumaSimNode(Node):
    """Simulator node around :class:`~puma_sim_bridge.model.PumaModel`."""

    def __init__(self, **kwargs):
        super().__init__('puma_sim', **kwargs)
        # The schema checks each value; RobotParams its cross-field rules (stiction).
        p = declare_parameters(self, _SCHEMA)
        _SCHEMA.validate(p)
        params = RobotParams(**{f.name: p[f.name] for f in dataclasses.fields(RobotParams)})
        self.executor_kind = p['executor']
        self._period = 1.0 / p['rate']
        self._n_sub = round(self._period / params.substep)
        if self._n_sub < 1 or abs(self._n_sub * params.substep - self._period) > 1e-12:
            raise ValueError(f'substep = {params.substep} s does not divide the control '
                             f'period {self._period} s')
        self._mode = p['mode']
        self._m_bar = tuple(float(x) for x in p['m_bar'])
        self._command_timeout = float(p['command_timeout'])
        self._timing_period = float(p['timing_period'])
        self._resend_timeout = float(p['lockstep_resend_timeout'])
        self._hold_at_start = bool(p['hold_at_start'])
        self._pause_ns = self._pause_target(p['pause_at'], -1)  # None: no pause set
        self._pause_requested = False   # ~/pause: at the next step boundary
        self._paused = False
        self.pauses = 0
        self.ignored = 0                # commands that came while paused

        self._model = PumaModel(params)
        self._names = list(self._model.joint_names)
        n = len(self._names)
        if len(self._m_bar) != n or len(p['initial_positions']) != n:
            raise ValueError(f'm_bar and initial_positions need {n} values')
        self._lock = threading.Lock()  # the model is stepped by one thread at a time
        self._tau = np.zeros(n)
        self.steps = 0
        self.rejected = 0
        self.timeouts = 0
        self.resends = 0
        self._k = 0
        self._published_k = -1
        self._pending_reset = None
        self._model.reset(tuple(float(x) for x in p['initial_positions']))
        self._q_meas_prev = self._model.measured_position()
        self._held = self._hold_at_start

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._js_pub = self.create_publisher(JointState, 'joint_states', qos)
        self._clock_pub = self.create_publisher(Clock, '/clock', QoSProfile(depth=10))
        # Diagnostics keep their last 100 messages for late-joining readers (a recorder).
        diagnostics = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._gt_pub = self.create_publisher(GroundTruth, '~/ground_truth', diagnostics)
        self._timing_pub = self.create_publisher(RealtimeTiming, '~/timing', diagnostics)
        self._timing = _TimingWindow()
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
        self._last_cmd_wall = -math.inf  # wall time of the last valid command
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
            f'{"on" if params.friction_enabled else "off"}')

    # -- state ------------------------------------------------------------------------------

    def _apply_reset(self, q0, payload, consume_step: bool) -> None:
        """
        Put the arm at rest at ``q0``, braked; the caller holds the lock.

        ``consume_step``: the reset takes the place of one step (lockstep), so time goes on
        by one period; in real time the pacing loop advances time itself.
        """
        self._model.reset(q0, payload)
        self._q_meas_prev = self._model.measured_position()
        self._held = self._hold_at_start
        self._tau = np.zeros(len(self._names))
        self._pending_reset = None
        if consume_step:
            self._k += 1
            self.steps += 1

    def _stamp_ns(self) -> int:
        """Return the stamp of the current step k, ns of simulated time."""
        return self._k * round(self._period * 1e9)

    def _sim_time(self) -> tuple[int, int]:
        ns = self._stamp_ns()
        return ns // 1_000_000_000, ns % 1_000_000_000

    def _pause_target(self, value, now_ns: int) -> int | None:
        """Return ``pause_at`` in ns (None: never); ValueError unless it is usable now."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value < 0.0:
            raise ValueError(f'pause_at = {value!r}: expected a time >= 0 s (0: never)')
        if value == 0.0:
            return None
        if self._mode != 'lockstep':
            raise ValueError('pause_at: lockstep mode only (real time follows the wall clock)')
        ns = round(value * 1e9)
        if ns <= now_ns:
            raise ValueError(f'pause_at = {value} s is not ahead of the simulated time '
                             f'{now_ns * 1e-9:.6f} s')
        return ns

    def _publish_or_pause(self) -> None:
        """Publish the current state, unless a pause is due at it; the caller holds the lock."""
        if not (self._pause_requested or
                (self._pause_ns is not None and self._stamp_ns() >= self._pause_ns)):
            self._publish()
            return
        self._pause_requested = False
        self._pause_ns = None  # one pause per setting of pause_at
        self._paused = True
        self.pauses += 1
        self._paused_pub.publish(Bool(data=True))
        self.get_logger().info(f'paused at t = {self._stamp_ns() * 1e-9:.6f} s (step '
                               f'{self._k}); call ~/resume to go on')

    def _publish(self) -> None:
        """Publish joint state, clock and ground truth of the current step."""
        m = self._model
        q_meas = m.measured_position()
        velocity = (q_meas - self._q_meas_prev) / self._period if self._k > 0 else \
            np.zeros_like(q_meas)
        effort = m.bias_torque() if self._held else m.applied_torque()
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
        self._published_k = self._k
        if not self._gt_pub.get_subscription_count():
            return
        gt = self._gt
        gt.header.stamp = js.header.stamp
        gt.position = m.true_position()
        gt.velocity = m.true_velocity()
        gt.friction_torque = m.friction_torque()
        gt.applied_effort = effort
        gt.payload_mass = float(m.payload_mass)
        gt.stability_measure = float(m.stability_measure(self._m_bar))
        self._gt_pub.publish(gt)

    def _advance(self, tau: np.ndarray | None) -> None:
        """
        Step one control period with a zero-order hold of ``tau``.

        ``tau`` None means no command yet: a held arm stays braked while time passes.
        """
        m = self._model
        self._q_meas_prev = m.measured_position()
        if tau is not None:
            self._held = False
            m.advance(tau, self._n_sub)
        elif not self._held:
            m.advance(np.zeros(len(self._names)), self._n_sub)
        self._k += 1
        self.steps += 1

    # -- commands ---------------------------------------------------------------------------

    def _valid_command(self, msg: Float64MultiArray) -> np.ndarray | None:
        data = np.asarray(msg.data, dtype=float)
        if data.shape != (len(self._names),):
            reason = f'expected {len(self._names)} efforts, got {data.size}'
        elif not np.isfinite(data).all():
            reason = 'non-finite effort'
        else:
            return data
        self.rejected += 1
        self.get_logger().warn(f'command rejected ({reason}); not applied',
                               throttle_duration_sec=1.0)
        return None

    def _on_command(self, msg: Float64MultiArray) -> None:
        tau = self._valid_command(msg)
        if tau is None:
            return
        self._last_cmd_wall = time.monotonic()
        if self._mode == 'realtime':
            with self._lock:  # the time is read inside: a state cannot go out in between
                self._tau = tau
                self._timing.on_command(time.monotonic())
            return
        with self._lock:
            if not self._running:
                return
            if self._paused:
                # The held state has not gone out: this command answers none of ours.
                self.ignored += 1
                self.get_logger().warn(f'command while paused: ignored ({self.ignored} so '
                                       'far)', throttle_duration_sec=1.0)
                return
            if self._pending_reset is not None:
                # This command answers the state before the reset: the reset replaces the
                # step, and the next command answers the reset state.
                self._apply_reset(*self._pending_reset, consume_step=True)
            else:
                self._tau = tau
                self._advance(tau)
            self._publish_or_pause()

    def _lockstep_watch(self) -> None:
        with self._lock:
            if self._paused:
                return  # nothing is out, nothing to re-send
            if self._published_k < 0:
                # Publish the first state once started, somebody listens and somebody
                # commands.
                if self._started.is_set() and self._js_pub.get_subscription_count() > 0 and \
                        self._cmd_sub.get_publisher_count() > 0:
                    self._publish_or_pause()
                    self._last_cmd_wall = time.monotonic()
                return
            if time.monotonic() - self._last_cmd_wall > self._resend_timeout:
                if self._pending_reset is not None:  # nobody answers: reset now
                    self._apply_reset(*self._pending_reset, consume_step=True)
                    self._publish_or_pause()
                    self._last_cmd_wall = time.monotonic()
                    return
                self.resends += 1
                self.get_logger().warn(
                    f'no command for {self._resend_timeout} s at step {self._k}: re-sending '
                    f'the state (resend {self.resends})', throttle_duration_sec=5.0)
                self._publish()
                self._last_cmd_wall = time.monotonic()

    def _on_start(self, request, response):
        response.success = not self._started.is_set()
        response.message = 'started' if response.success else 'already running'
        self._started.set()
        return response

    def _on_pause(self, request, response):
        with self._lock:
            if self._mode != 'lockstep':
                response.success = False
                response.message = 'pause: lockstep mode only (real time follows the wall clock)'
            elif self._paused or self._pause_requested:
                response.success = False
                response.message = 'already paused' if self._paused else \
                    'already pausing at the next step'
            else:
                self._pause_requested = True
                response.success = True
                response.message = 'pausing at the next step boundary'
        return response

    def _on_resume(self, request, response):
        with self._lock:
            if not self._paused:
                response.success = False
                response.message = 'not paused'
                return response
            self._paused = False
            self._paused_pub.publish(Bool(data=False))
            self._publish()
            self._last_cmd_wall = time.monotonic()
            response.success = True
            response.message = f'resumed at t = {self._stamp_ns() * 1e-9:.6f} s'
        self.get_logger().info(response.message)
        return response

    def _realtime_loop(self) -> None:
        while not self._started.wait(0.1):
            if not (self._running and self.context.ok()):
                return
        timing = self._timing
        next_wall = time.monotonic()
        next_report = next_wall + self._timing_period
        while self._running and self.context.ok():
            with self._lock:
                self._publish()
                timing.on_publish(time.monotonic())
            next_wall += self._period
            now = time.monotonic()
            if now >= next_report:
                self._publish_timing(now)
                next_report += self._timing_period
            delay = next_wall - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            else:
                timing.overruns += 1
                next_wall = time.monotonic()  # overran: do not catch up in a burst
            with self._lock:
                timing.on_step()
                fresh = time.monotonic() - self._last_cmd_wall <= self._command_timeout
                if self._held and not fresh:
                    self._advance(None)  # still braked, waiting for the first command
                    continue
                if not fresh:
                    self.timeouts += 1
                    self.get_logger().warn(
                        f'no command for {self._command_timeout} s: zero torque '
                        f'({self.timeouts} periods so far)', throttle_duration_sec=1.0)
                    self._tau = np.zeros(len(self._names))
                self._advance(self._tau)

    def _publish_timing(self, now: float) -> None:
        t = self._timing
        msg = RealtimeTiming()
        msg.header.stamp.sec, msg.header.stamp.nanosec = self._sim_time()
        msg.window = now - t.window_start
        msg.steps = self.steps
        msg.commands = t.commands
        msg.answered = t.answered
        msg.late = t.late
        msg.timeouts = self.timeouts
        msg.overruns = t.overruns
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
                        target = self._pause_target(p.value, self._stamp_ns())
                    except ValueError as e:
                        return SetParametersResult(successful=False, reason=str(e))
                    self._pause_ns = target
                continue
            if p.name != 'payload_mass':
                continue  # read-only ones never get here once declared
            mass = float(p.value)
            if not hasattr(self, '_model'):
                continue  # the declaration itself: the model is built from it
            with self._lock:  # between two steps: the state is kept, only the mass changes
                self._model.set_payload(mass)
            self.get_logger().info(f'payload now {mass} kg (step {self._k})')
        return SetParametersResult(successful=True)

    # -- service ----------------------------------------------------------------------------

    def _on_reset(self, request, response):
        q0 = tuple(request.initial_positions) or (0.0,) * len(self._names)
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
            if self._mode == 'lockstep' and self._published_k >= 0 and not self._paused:
                self._pending_reset = (q0, payload)
                when = 'at the next step'
            else:
                self._apply_reset(q0, payload, consume_step=False)
                self._last_cmd_wall = -math.inf  # the brake holds until a new command
                when = 'now (the held state, on resume)' if self._paused else 'now'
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


def main(args=None) -> int:
    """Run the simulator node until shut down; return the exit code."""
    # In real time the pacing runs in its own thread; the executor serves commands/services.
    return run_node(PumaSimNode, 'puma_sim', lambda node: node.executor_kind, args)


if __name__ == '__main__':
    sys.exit(main())
