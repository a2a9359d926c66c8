#!/usr/bin/env python3
"""
Hold after a move, per TDE law: drift and torque activity, printed, never asserted.

Over DDS in lockstep (the experiment harness), default scenario (3 kg payload, Coulomb
friction and stiction on), the controller with ``reference: hold``: at 0.2 s a
trajectory_msgs/JointTrajectory moves every joint from 0 to (0.5, 0.8, -0.2) rad in 3 s,
starting at 0.5 s of simulated time (stamped, so that every run is the same); the
reference then holds that point. Printed per law, over the hold from 4 s to 14 s:

- the largest |q_d - q_true| in encoder counts (6.39e-6 rad);
- the torque's total variation per second (N m/s) and its half-range (N m): the
  stick-slip limit cycle of the integral sliding action against stiction shows here.

Run with tools/ws_env.sh python benchmarks/hold_after_move.py (about 1 min).
"""

import time

import numpy as np

from tde_experiments.harness import run_closed_loop

COUNT = 6.391586616190171e-06   # rad, the simulated encoder's resolution
GOAL = [0.5, 0.8, -0.2]
LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')


def send_move(loop) -> None:
    """Publish the move (an event of the harness: the simulator waits meanwhile)."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    pub = loop.node.create_publisher(JointTrajectory, '/tde_fuzzy_controller/joint_trajectory',
                                     10)
    end = time.monotonic() + 5.0
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        loop.spin_once(0.05)
    msg = JointTrajectory()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 0, 500_000_000
    msg.joint_names = ['waist', 'shoulder', 'elbow']
    msg.points = [JointTrajectoryPoint(positions=GOAL, time_from_start=Duration(sec=3))]
    pub.publish(msg)


def main() -> None:
    print('law        max |q_d - q_true| [counts]   torque TV/s [N m/s]      half-range [N m]')
    for law in LAWS:
        run = run_closed_loop(law, 14.0, controller_params={'reference': 'hold'},
                              events=[(0.2, send_move)])
        hold = run.t >= 4.0
        drift = np.nanmax(np.abs(run.true_error[hold]), axis=0) / COUNT
        effort = run.effort[hold]
        tv = np.abs(np.diff(effort, axis=0)).sum(axis=0) / (run.t[hold][-1] - run.t[hold][0])
        half = (effort.max(axis=0) - effort.min(axis=0)) / 2.0
        print(f'{law:10s} {np.array2string(drift, precision=2):28s} '
              f'{np.array2string(tv, precision=1):24s} {np.array2string(half, precision=2)}')


if __name__ == '__main__':
    main()
