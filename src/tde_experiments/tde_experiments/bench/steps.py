"""
Micro-benchmarks of the control step and the lockstep loop, for the ``bench`` executable.

Everything here returns numbers (percentiles in microseconds, wall times) and asserts
nothing: timing on a shared machine is reported, not tested.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import TdeController
from tde_fuzzy_controller.core.trajectory import QuinticProfile

__all__ = ['bench_controller', 'in_process_loop', 'joint_names', 'law_step_us', 'node_step_us',
           'percentiles_us', 'substep_us']


def percentiles_us(us) -> dict:
    """Return median, p99 and max of samples already in microseconds."""
    a = np.asarray(us, dtype=float)
    return {'median': float(np.median(a)), 'p99': float(np.percentile(a, 99)),
            'max': float(a.max())}


def joint_names(n: int) -> list[str]:
    """Return the paper's three joint names for n = 3, else generic names j0 .. j(n-1)."""
    return ['waist', 'shoulder', 'elbow'] if n == 3 else [f'j{i}' for i in range(n)]


def _config(law: str, n: int) -> ControllerConfig:
    """Return the default configuration, its per-joint values repeated for n joints."""
    d = ControllerConfig()

    def per_joint(values):
        return tuple(values[i % len(values)] for i in range(n))
    return ControllerConfig(joints=tuple(joint_names(n)), law=law, kp=per_joint(d.kp),
                            kd=per_joint(d.kd), m_bar=per_joint(d.m_bar),
                            effort_limits=per_joint(d.effort_limits), k=per_joint(d.k),
                            gamma=per_joint(d.gamma))


def _state_stream(n: int, k: int) -> np.ndarray:
    """Return the positions of a generic n-joint state stream at sample ``k``, rad."""
    return 1e-4 * np.sin(0.01 * k) * np.arange(1.0, n + 1.0)


def law_step_us(law: str, n: int = 3, samples: int = 20000) -> dict:
    """Return percentiles of the core step (reference + law) for ``n`` joints, us."""
    cfg = _config(law, n)
    core = TdeController(cfg)
    core.reset(np.zeros(n), np.full(n, 5.0))
    profile = QuinticProfile(cfg.trajectory, np.zeros(n))
    q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
    out = np.zeros(samples)
    for k in range(samples):
        q = _state_stream(n, k)
        t0 = time.perf_counter()
        profile.sample(k * 0.002, q_d, dq_d, ddq_d)
        core.step(q, 0.002, q_d, dq_d, ddq_d)
        out[k] = (time.perf_counter() - t0) * 1e6
    return percentiles_us(out)


def _fill(msg, n: int, k: int) -> None:
    """Write sample ``k`` of the state stream into the JointState ``msg`` (every 2 ms)."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    msg.position = _state_stream(n, k).tolist()


@contextlib.contextmanager
def bench_controller(law: str, n: int = 3):
    """
    Yield a real controller node fed by hand: ``(node, msg, feed)``.

    ``feed(k)`` writes sample ``k`` of a generic state stream into the JointState ``msg``
    (:func:`_fill`) and calls the node's joint-state callback, as its subscription would.
    Its two publishers are no-ops, and it fills its state message as if somebody listened,
    so the work is the node's own without DDS.
    """
    import domain_coordinator
    import rclpy
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState

    from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode
    from tde_fuzzy_controller.ros.parameters import PARAMETERS
    cfg = _config(law, n)
    # The samples come as fast as the loop runs, not every 2 ms: a stall of this process
    # (the VM stops it for up to ~0.1 s) must not trip the watchdog and send the rest of
    # the samples down the FAULT path instead of the control step measured here.
    # The reference of the figures: the paper's protocol, as the core loop samples it.
    overrides = [Parameter('law', value=law), Parameter('joints', value=list(cfg.joints)),
                 Parameter('state_timeout', value=3600.0),
                 Parameter('reference', value='paper_protocol')]
    # Every per-joint parameter (a list of one number per default joint), repeated to n.
    for name, spec in PARAMETERS.items():
        d = spec.default
        if name != 'joints' and isinstance(d, list) and len(d) == 3 and \
                all(isinstance(x, float) for x in d):
            overrides.append(Parameter(name, value=[d[i % 3] for i in range(n)]))
    context = rclpy.Context()
    with domain_coordinator.domain_id() as domain:
        rclpy.init(context=context, domain_id=domain)
        rclpy.logging.set_logger_level('tde_fuzzy_controller',
                                       rclpy.logging.LoggingSeverity.WARN)
        # Nothing spins its control path but the caller (no watchdog thread beside it).
        node = TdeFuzzyControllerNode(context=context, parameter_overrides=overrides,
                                      spin_control=False)
        try:
            node._cmd_pub.publish = lambda msg: None
            node._state_pub.publish = lambda msg: None
            # Fill the state message as if somebody listened.
            node._state_pub.get_subscription_count = lambda: 1
            msg = JointState()
            msg.name = list(cfg.joints)
            msg.effort = [5.0] * n

            def feed(k: int) -> None:
                _fill(msg, n, k)
                node._on_joint_state(msg)
            yield node, msg, feed
            if node.activations != 1 or node.rejected:
                raise RuntimeError(f'the bench left the control path: {node.activations} '
                                   f'activations, {node.rejected} rejected')
        finally:
            node.destroy_node()
            rclpy.shutdown(context=context)


def node_step_us(law: str, n: int = 3, samples: int = 20000) -> tuple[dict, dict]:
    """
    Return percentiles of the node's whole joint-state callback and of its compute time, us.

    The node is real (parameters, message conversion, checks, reference, law, state message
    filled as for a subscriber, :func:`bench_controller`); the compute time is the node's
    own figure (joint state in to torque ready, as published in ControllerState.compute_time).
    """
    callback = np.zeros(samples)
    compute = np.zeros(samples)
    with bench_controller(law, n) as (node, msg, feed):
        for k in range(samples):
            _fill(msg, n, k)   # outside the time taken
            t0 = time.perf_counter()
            node._on_joint_state(msg)
            callback[k] = (time.perf_counter() - t0) * 1e6
            compute[k] = node._state.compute_time * 1e6
    return percentiles_us(callback), percentiles_us(compute)


def substep_us(samples: int = 20000, robot: str = 'at2') -> dict:
    """
    Return the cost of one physics substep of the simulator (armature + friction), us.

    Three cases: ``rest`` and ``moving`` are percentiles of single ``step`` calls, the arm
    held by its gravity torque (stuck: friction's sticking branch) or driven by slowly
    varying torques (sliding); ``advance_rest`` is the mean per substep of one ``advance``
    call of ``samples`` substeps at rest (the lockstep simulator's path, no per-call cost).
    ``robot`` is a simulator preset, at its initial position.
    """
    from puma_sim_bridge.robots import load_robot
    arm = load_robot(robot)
    q0 = arm.values['initial_positions']
    with arm.model() as model:
        model.reset(q0)
        tau = model.bias_torque()
        rest = np.zeros(samples)
        for i in range(samples):
            t0 = time.perf_counter()
            model.step(tau)
            rest[i] = (time.perf_counter() - t0) * 1e6
        model.reset(q0)
        t0 = time.perf_counter()
        model.advance(tau, samples)
        advance = (time.perf_counter() - t0) * 1e6 / samples
        model.reset(q0)
        moving = np.zeros(samples)
        # Beyond breakaway on every joint, slowly varying (the AT2's: 12 and 9 N m).
        amplitude = np.array([12.0, 9.0, 0.0]) if arm.n == 3 else \
            0.1 * np.array(arm.values['effort_limits'])
        rates = 0.002 + 0.001 * np.arange(arm.n)
        for k in range(samples):
            torque = tau + amplitude * np.sin(k * rates)
            t0 = time.perf_counter()
            model.step(torque)
            moving[k] = (time.perf_counter() - t0) * 1e6
    return {'rest': percentiles_us(rest), 'moving': percentiles_us(moving),
            'advance_rest_mean': advance}


def in_process_loop(duration: float = 20.0, law: str = 'tde_fuzzy', period: float = 0.002,
                    substeps: int = 4) -> dict:
    """
    Run the protocol with the simulator's model and the controller core in this process.

    No ROS, no DDS: the cost of the physics and the law alone. Returns wall time, real-time
    factor, per-step controller time and the max tracking error (deg) per joint.
    """
    from puma_sim_bridge.model import PumaModel, RobotParams
    cfg = ControllerConfig(law=law)
    core = TdeController(cfg)
    with PumaModel(RobotParams()) as model:
        model.reset()
        core.reset(model.measured_position(), model.bias_torque())
        profile = QuinticProfile(cfg.trajectory, model.measured_position())
        n = cfg.n
        q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
        steps = int(round(duration / period)) + 1
        step_us = np.zeros(steps)
        worst = np.zeros(n)
        start = time.perf_counter()
        for k in range(steps):
            q = model.measured_position()
            t0 = time.perf_counter()
            profile.sample(k * period, q_d, dq_d, ddq_d)
            tau = core.step(q, period, q_d, dq_d, ddq_d)
            step_us[k] = (time.perf_counter() - t0) * 1e6
            np.maximum(worst, np.abs(core.e), out=worst)
            model.advance(tau, substeps)
        wall = time.perf_counter() - start
    return {'law': law, 'wall_time_s': wall, 'real_time_factor': duration / wall,
            'controller_step_us': percentiles_us(step_us),
            'max_error_deg': np.degrees(worst).tolist()}
