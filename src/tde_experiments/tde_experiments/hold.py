"""
The hold after a move, per law: how far the arm drifts and how busy the torque is.

Over DDS in lockstep (:func:`~tde_experiments.harness.run_closed_loop`), default scenario
(3 kg payload, Coulomb friction and stiction on), the controller with ``reference: hold``: at
0.2 s a trajectory_msgs/JointTrajectory moves every joint from 0 to :data:`GOAL` in 3 s,
starting at 0.5 s of simulated time (stamped, so that every run is the same); the reference
then holds that point. Measured over the hold from 4 s to 14 s:

- ``drift``: the largest |q_d - q_true| per joint, in encoder counts (6.39e-6 rad);
- ``tv_per_s``: the torque's total variation per second, N m/s, and ``half_range``, N m:
  the stick-slip limit cycle of the integral sliding action against stiction shows here.

Used by ``benchmarks/hold_after_move.py`` and the system test ``test/test_hold_quiet.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tde_experiments.harness import ClosedLoop, run_closed_loop
from tde_experiments.trajectory_commands import Commander, trajectory_message

__all__ = ['COUNT', 'GOAL', 'HoldResult', 'hold_after_move']

COUNT = 6.391586616190171e-06   # rad, the simulated encoder's resolution
GOAL = (0.5, 0.8, -0.2)         # rad, where the move ends
MOVE_START = 0.5                # s, the trajectory's stamp
MOVE_TIME = 3                   # s, its time_from_start
HOLD_FROM = 4.0                 # s: the hold measured, 0.5 s after the move ends
DURATION = 14.0                 # s of simulated time


@dataclass(frozen=True)
class HoldResult:
    """One law's hold, per joint: drift (counts), torque TV per second, half-range."""

    law: str
    quiet: bool
    drift: np.ndarray        # encoder counts, max |q_d - q_true|
    drift_last_5s: np.ndarray   # encoder counts, the same over the hold's last 5 s
    tv_per_s: np.ndarray     # N m/s
    half_range: np.ndarray   # N m


def _send_move(loop: ClosedLoop) -> None:
    """Publish the move (an event of the harness: the simulator waits meanwhile)."""
    Commander(loop).publish(trajectory_message(['waist', 'shoulder', 'elbow'],
                                               [(GOAL, MOVE_TIME)], start=MOVE_START))


def hold_after_move(law: str, quiet: bool, wall_timeout: float = 400.0) -> HoldResult:
    """Run the move and the hold with ``law``, the quiet hold on or off (rest.quiet)."""
    run = run_closed_loop(law, DURATION, wall_timeout=wall_timeout,
                          controller_params={'reference': 'hold', 'rest.quiet': quiet},
                          events=[(0.2, _send_move)])
    hold = run.t >= HOLD_FROM
    if not hold.any() or np.isnan(run.true_error[hold]).all():
        raise RuntimeError(f'{law}: no hold recorded')
    effort = run.effort[hold]
    seconds = run.t[hold][-1] - run.t[hold][0]
    return HoldResult(law=law, quiet=quiet,
                      drift=np.nanmax(np.abs(run.true_error[hold]), axis=0) / COUNT,
                      drift_last_5s=np.nanmax(np.abs(run.true_error[run.t >= DURATION - 5.0]),
                                              axis=0) / COUNT,
                      tv_per_s=np.abs(np.diff(effort, axis=0)).sum(axis=0) / seconds,
                      half_range=(effort.max(axis=0) - effort.min(axis=0)) / 2.0)
