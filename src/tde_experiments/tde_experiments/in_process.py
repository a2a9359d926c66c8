"""
Closed loops in this process, without ROS: the simulator's model and the controller core.

The same physics (:class:`puma_sim_bridge.model.PumaModel`, 4 substeps per 2 ms period) and
the same control path as the nodes (planner, law, quiet hold), stepped in one loop: about
16x faster than real time, so that a benchmark or a test can afford many runs. Trajectories
are planned as the node plans them: at the step they arrive, from the current desired
state, the reference being followed passed on for a future start.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.joint_trajectory import (JointTrajectory, plan,
                                                        TrajectoryLimits, TrajectoryPoint)
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import RestConfig

__all__ = ['Command', 'InProcessRun', 'PERIOD_NS', 'run_in_process']

PERIOD_NS = 2_000_000


@dataclass(frozen=True)
class Command:
    """A trajectory that arrives at ``at_ns`` (ns) and starts at ``start_ns`` (0: then)."""

    at_ns: int
    points: Sequence[TrajectoryPoint]
    start_ns: int = 0


@dataclass
class InProcessRun:
    """One run's recorded steps (from ``record_from``): time, desired, true, torque."""

    t: np.ndarray            # s
    position_desired: np.ndarray
    position_true: np.ndarray
    effort: np.ndarray
    saturated_steps: int


def run_in_process(law: str, duration: float, commands: Sequence[Command] = (), *,
                   payload: float = 3.0, kp: Sequence[float] | None = None,
                   rest: RestConfig | None = None, record_from: float = 0.0) -> InProcessRun:
    """
    Run ``law`` for ``duration`` s from rest at zero, the reference holding until commanded.

    ``kp`` overrides the gains, ``rest`` the quiet hold (default: on). Raises
    TrajectoryError if a command is refused, as the node would log it.
    """
    from puma_sim_bridge.model import PumaModel, RobotParams
    config = ControllerConfig(law=law) if kp is None else ControllerConfig(law=law, kp=tuple(kp))
    core = TdeController(LawSetup(config, rest=rest or RestConfig()))
    n = config.n
    limits = TrajectoryLimits(config.joints, (-3.0,) * n, (3.0,) * n, (6.0,) * n)
    q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
    pending = sorted(commands, key=lambda c: c.at_ns)
    rows: dict[str, list] = {'t': [], 'qd': [], 'q': [], 'tau': []}
    saturated = 0
    with PumaModel(RobotParams(payload_mass=payload)) as model:
        model.reset()
        core.reset(model.measured_position(), model.bias_torque())
        reference = JointTrajectory.hold(0, model.measured_position())
        for k in range(int(round(duration * 1e9 / PERIOD_NS)) + 1):
            now = k * PERIOD_NS
            while pending and pending[0].at_ns <= now:
                command = pending.pop(0)
                reference = plan(config.joints, command.points, command.start_ns, now, q_d,
                                 dq_d, ddq_d, limits, previous=reference)
            reference.sample(now, q_d, dq_d, ddq_d)
            tau = core.step(model.measured_position(), PERIOD_NS * 1e-9, q_d, dq_d, ddq_d)
            saturated += int(core.saturated.any())
            if now * 1e-9 >= record_from:
                rows['t'].append(now * 1e-9)
                rows['qd'].append(q_d.copy())
                rows['q'].append(np.array(model.true_position()))
                rows['tau'].append(tau.copy())
            model.advance(tau, 4)
    return InProcessRun(t=np.array(rows['t']), position_desired=np.array(rows['qd']),
                        position_true=np.array(rows['q']), effort=np.array(rows['tau']),
                        saturated_steps=saturated)
