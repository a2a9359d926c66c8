#!/usr/bin/env python3
"""
How sensitive the quiet hold is to rest.fade_time: printed, never asserted.

In-process, no ROS: the simulator's model (PumaModel, friction on) and the controller core
in one loop at 500 Hz, the reference held at activation, then a 3 s move (JointTrajectory,
positions only) to each of five goals and payloads, then 10 s of hold. Printed for TDC (no
compensator, nothing to fade) and, for each fade time, each compensated law: the largest
torque TV per second (N m/s) and drift (counts) over the five holds and three joints, from
0.5 s after the move's end. The README's "4 to 15 ms measured quiet; from 20 ms TDE-TSM
hunts again" comes from here.

Run with tools/ws_env.sh python benchmarks/hold_fade_time.py [FADE_TIME ...] (about 20 s
per fade time).
"""

import sys

import numpy as np
from puma_sim_bridge.model import PumaModel, RobotParams
from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.joint_trajectory import (JointTrajectory, NS, plan,
                                                        TrajectoryLimits, TrajectoryPoint)
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import RestConfig

COUNT = 6.391586616190171e-06   # rad
PERIOD_NS = 2_000_000
MOVE_NS = 3 * NS
# (goal rad, payload kg): the benchmark's move, then four others across the workspace.
CASES = [((0.5, 0.8, -0.2), 3.0), ((0.274, -0.041, -0.918), 3.0),
         ((-0.967, 0.883, 0.826), 0.0), ((0.213, 0.74, 0.087), 3.0),
         ((0.87, 0.887, -0.995), 1.5)]
LAWS = ('tde_ivf', 'tde_tsm', 'tde_fuzzy')
JOINTS = ('waist', 'shoulder', 'elbow')


def hold(law: str, rest: RestConfig, goal, payload: float) -> tuple[float, float]:
    """Return (max torque TV/s, max drift in counts) of one hold, over the joints."""
    core = TdeController(LawSetup(ControllerConfig(law=law), rest=rest))
    limits = TrajectoryLimits(JOINTS, (-3.0,) * 3, (3.0,) * 3, (6.0,) * 3)
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    taus, errors = [], []
    with PumaModel(RobotParams(payload_mass=payload)) as model:
        model.reset()
        core.reset(model.measured_position(), model.bias_torque())
        reference = JointTrajectory.hold(0, model.measured_position())
        for k in range(int(14.5 / 0.002) + 1):
            now = k * PERIOD_NS
            if k == 100:   # at 0.2 s: the move, starting at 0.5 s
                reference = plan(JOINTS, [TrajectoryPoint(goal, MOVE_NS)], NS // 2, now,
                                 q_d, dq_d, ddq_d, limits)
            reference.sample(now, q_d, dq_d, ddq_d)
            tau = core.step(model.measured_position(), 0.002, q_d, dq_d, ddq_d)
            if now >= NS // 2 + MOVE_NS + NS // 2:   # the hold from 0.5 s after the move
                taus.append(tau.copy())
                errors.append(np.abs(q_d - model.true_position()) / COUNT)
            model.advance(tau, 4)
    taus = np.array(taus)
    tv = np.abs(np.diff(taus, axis=0)).sum(axis=0) / (0.002 * (len(taus) - 1))
    return float(tv.max()), float(np.max(errors))


def main() -> None:
    fades = [float(x) for x in sys.argv[1:]] or [0.004, 0.01, 0.015, 0.02, 0.05]
    print('fade_time [s]  law        max TV/s [N m/s]  max drift [counts]  (5 holds)')
    rows = [hold('tdc', RestConfig(), g, p) for g, p in CASES]   # no compensator: no fade
    print(f'{"-":14s} {"tdc":10s} {max(r[0] for r in rows):16.1f} '
          f'{max(r[1] for r in rows):19.2f}', flush=True)
    for fade in fades:
        for law in LAWS:
            rows = [hold(law, RestConfig(fade_time=fade), g, p) for g, p in CASES]
            print(f'{fade:<14g} {law:10s} {max(r[0] for r in rows):16.1f} '
                  f'{max(r[1] for r in rows):19.2f}', flush=True)


if __name__ == '__main__':
    main()
