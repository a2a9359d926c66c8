#!/usr/bin/env python3
"""
Benchmark of the closed loop: printed and written as JSON, never asserted.

Measures, on this machine, in one run:
  1. the 20 s protocol over DDS in lockstep (simulator and controller as separate processes):
     wall time, real-time factor, and the controller's compute time per step as it reports it
     in /tde_fuzzy_controller/state;
  2. the same protocol in one process without ROS (model + controller core), for the cost of
     the physics and the law alone;
  3. micro-benchmarks: the controller step (reference + law) and one physics substep.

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

    sub = substep_us()
    print(f'\n[3] physics substep (0.5 ms, armature + friction): median {sub["median"]:.1f} us, '
          f'p99 {sub["p99"]:.1f} us')

    os.makedirs(os.path.dirname(args.json) or '.', exist_ok=True)
    with open(args.json, 'w') as f:
        json.dump({'machine': {'node': platform.node(), 'cores': os.cpu_count(),
                               'python': platform.python_version()},
                   'dds_lockstep': dds, 'in_process': local, 'substep_us': sub}, f, indent=2)
    print(f'\nwritten: {args.json}')


if __name__ == '__main__':
    main()
