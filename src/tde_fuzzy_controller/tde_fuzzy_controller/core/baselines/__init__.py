"""
BASELINE controllers to compare the TDE laws with; they are not the model-free product.

Both have the interface of ``tde_fuzzy_controller.core.laws.TdeController`` (``reset(q0, tau0)``,
``step(q, dt, q_d, dq_d, ddq_d)`` and the same per-joint attributes ``e``, ``de``, ``dq``,
``ddq_prev``, ``s``, ``tde``, ``injection``, ``compensator``, ``effort_unsaturated``,
``effort``, ``saturated``), so a node and a recorder can run and log them alike; ``s`` is the
paper's integral sliding variable computed the same way for every controller.

- :class:`PidEffortController` is what a ros2_control user gets from
  joint_trajectory_controller with an effort command interface: one PID per joint plus
  velocity feed-forward. It needs what TDE does not: gains tuned on this robot (its
  inertias, gravity and friction are fought by feedback alone; see
  ``benchmarks/baseline_tuning.py``), an integrator and its clamp to hold gravity, and,
  for a start without a sag, the holding torque as the integrator's seed.
- :class:`ComputedTorqueController` is the classical model-based law
  tau = M(q) (ddq_d + KD de + KP e) + h(q, dq). It needs the arm's rigid-body model (URDF
  with link masses and inertias), the payload and the rotor inertias (assumed, as from a
  datasheet), and PyBullet to evaluate M and h at every step; it has no friction model.

The TDE laws need none of that: the constant M-bar, the gains and the last torque.
"""

from tde_fuzzy_controller.core.baselines.computed_torque import (ComputedTorqueConfig,
                                                                 ComputedTorqueController)
from tde_fuzzy_controller.core.baselines.pid import PidConfig, PidEffortController, TUNED_GAINS

__all__ = [
    'ComputedTorqueConfig',
    'ComputedTorqueController',
    'PidConfig',
    'PidEffortController',
    'TUNED_GAINS',
]
