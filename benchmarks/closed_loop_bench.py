#!/usr/bin/env python3
"""
Benchmark of the closed loop: printed and written as JSON, never asserted.

Measures, on this machine, in one run:
  1. the 20 s protocol over DDS in lockstep (simulator and controller as separate processes):
     wall time, real-time factor, and the controller's compute time per step as it reports it
     in /tde_fuzzy_controller/state;
  2. the same protocol in one process without ROS (model + controller core), for the cost of
     the physics and the law alone;
  3. micro-benchmarks: the controller step (reference + law) of every law, the controller
     node's whole joint-state callback without the DDS publish, and one physics substep.

Run with `make bench` (or tools/ws_env.sh python benchmarks/closed_loop_bench.py).
"""

import argparse
import json
import os
import platform
import time

import numpy as np

from puma_sim_bridge.model import PumaModel, RobotParams
from tde_fuzzy_controller.closed_loop import run_closed_loop
from tde_fuzzy_controller.config import ControllerConfig
from tde_fuzzy_controller.laws import TdeController
from tde_fuzzy_controller.trajectory import QuinticProfile


def _percentiles(us):
    us = np.asarray(us)
    return {'median': float(np.median(us)), 'p99': float(np.percentile(us, 99)),
            'max': float(us.max())}


def in_process_loop(duration=20.0, period=0.002, substeps=4):
    """Run the protocol with model and core in this process; return (wall s, per-step us)."""
    model = PumaModel(RobotParams())
    model.reset()
    cfg = ControllerConfig()
    core = TdeController(cfg)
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
    model.close()
    return wall, step_us, np.degrees(worst)


def law_step_us(law, n=20000):
    """Return percentiles of the core step (reference + law) of ``law``, us."""
    cfg = ControllerConfig(law=law)
    core = TdeController(cfg)
    core.reset([0.0, 0.0, 0.0], [0.0, 20.0, 5.0])
    profile = QuinticProfile(cfg.trajectory, [0.0, 0.0, 0.0])
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    samples = np.zeros(n)
    for k in range(n):
        q = 1e-4 * np.sin(0.01 * k) * np.array([1.0, 2.0, 3.0])
        t0 = time.perf_counter()
        profile.sample(k * 0.002, q_d, dq_d, ddq_d)
        core.step(q, 0.002, q_d, dq_d, ddq_d)
        samples[k] = (time.perf_counter() - t0) * 1e6
    return _percentiles(samples)


def node_callback_us(law, n=20000):
    """
    Return percentiles of the node's joint-state callback, and of its compute time, us.

    The node is real (parameters, message conversion, checks, reference, law, state message);
    only its two publishers are replaced by no-ops, so the number is the node's own work
    without DDS. The compute time is what the node reports in its state message: from the
    joint state to the torque ready (checks, reference, law), without filling the state.
    """
    import rclpy
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from tde_fuzzy_controller.node import TdeFuzzyControllerNode
    import domain_coordinator
    context = rclpy.Context()
    reservation = domain_coordinator.domain_id()
    rclpy.init(context=context, domain_id=reservation.__enter__())
    node = TdeFuzzyControllerNode(context=context,
                                  parameter_overrides=[Parameter('law', value=law)])
    node._cmd_pub.publish = lambda msg: None
    node._state_pub.publish = lambda msg: None
    msg = JointState()
    msg.name = ['waist', 'shoulder', 'elbow']
    msg.effort = [0.0, 20.0, 5.0]
    samples = np.zeros(n)
    compute = np.zeros(n)
    for k in range(n):
        ns = k * 2_000_000
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.position = (1e-4 * np.sin(0.01 * k) * np.array([1.0, 2.0, 3.0])).tolist()
        t0 = time.perf_counter()
        node._on_joint_state(msg)
        samples[k] = (time.perf_counter() - t0) * 1e6
        compute[k] = node._state.compute_time * 1e6
    node.destroy_node()
    rclpy.shutdown(context=context)
    reservation.__exit__(None, None, None)
    return _percentiles(samples), _percentiles(compute)


def substep_us(n=20000):
    """Return the median wall time of one physics substep, us."""
    model = PumaModel(RobotParams())
    model.reset()
    tau = model.bias_torque()
    samples = np.zeros(n)
    for i in range(n):
        t0 = time.perf_counter()
        model.step(tau)
        samples[i] = (time.perf_counter() - t0) * 1e6
    model.close()
    return _percentiles(samples)


def main():
    """Run the benchmarks and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--json', default='results/bench/closed_loop.json')
    args = parser.parse_args()

    print(f'machine: {platform.node()} {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} cores, Python {platform.python_version()}')
    run = run_closed_loop('tdc', args.duration)
    ct = run.compute_time * 1e6
    dds = {'wall_time_s': run.wall_time, 'real_time_factor': run.real_time_factor,
           'startup_s': run.startup_time, 'steps': len(run.t),
           'controller_compute_us': _percentiles(ct),
           'max_error_deg': run.max_error_deg().tolist()}
    print(f'\n[1] {args.duration:g} s protocol over DDS, lockstep, 2 processes + monitor')
    print(f'    wall {run.wall_time:.2f} s, real-time factor {run.real_time_factor:.2f}x, '
          f'{len(run.t)} steps, start-up {run.startup_time:.2f} s (not counted)')
    print(f'    controller compute per step: median {np.median(ct):.1f} us, '
          f'p99 {np.percentile(ct, 99):.1f} us, max {ct.max():.1f} us')

    wall, step_us, worst = in_process_loop(args.duration)
    local = {'wall_time_s': wall, 'real_time_factor': args.duration / wall,
             'controller_step_us': _percentiles(step_us), 'max_error_deg': worst.tolist()}
    print(f'\n[2] same protocol in one process, no ROS')
    print(f'    wall {wall:.2f} s, real-time factor {args.duration / wall:.1f}x')
    print(f'    controller step (reference + law): median {np.median(step_us):.1f} us, '
          f'p99 {np.percentile(step_us, 99):.1f} us')
    print(f'    max error [deg] {np.round(worst, 5).tolist()} '
          f'(DDS run: {np.round(run.max_error_deg(), 5).tolist()})')

    laws = {}
    print('\n[3] per law, in process, median / p99 us: core step (reference + law) | node '
          'compute time (state to torque) | node callback without DDS publish')
    for law in ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy'):
        core_us = law_step_us(law)
        node_us, compute_us = node_callback_us(law)
        laws[law] = {'core_step_us': core_us, 'node_compute_us': compute_us,
                     'node_callback_us': node_us}
        print(f'    {law:<10} {core_us["median"]:5.1f} / {core_us["p99"]:5.1f} | '
              f'{compute_us["median"]:5.1f} / {compute_us["p99"]:5.1f} | '
              f'{node_us["median"]:5.1f} / {node_us["p99"]:5.1f}')
    sub = substep_us()
    print(f'    physics substep (0.5 ms, armature + friction): median {sub["median"]:.1f} us, '
          f'p99 {sub["p99"]:.1f} us')

    os.makedirs(os.path.dirname(args.json) or '.', exist_ok=True)
    with open(args.json, 'w') as f:
        json.dump({'machine': {'node': platform.node(), 'cores': os.cpu_count(),
                               'python': platform.python_version()},
                   'dds_lockstep': dds, 'in_process': local, 'laws': laws,
                   'substep_us': sub}, f, indent=2)
    print(f'\nwritten: {args.json}')


if __name__ == '__main__':
    main()
