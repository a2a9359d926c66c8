"""
Baseline: the per-joint PID that ros2_control's joint_trajectory_controller runs on effort.

With an effort command interface, joint_trajectory_controller (JTC) maps the trajectory
following error of every joint to a torque through one control_toolbox ``Pid`` per joint::

    tau = ff_velocity_scale * dq_d + P e + i_term + D de,   i_term += I e dt

with e = q_d - q and de = dq_d - dq. The integral is accumulated as a torque (``i_term``, in
N m, so a change of I later is bumpless) and clamped to [-i_clamp, i_clamp]; with
``antiwindup`` the accumulated term itself is clamped (control_toolbox's ``antiwindup: true``),
without it only the value added to the command is (the term keeps integrating behind the
clamp). JTC leaves limiting the effort to the hardware; here the command is clipped to the
effort limits like every other law of the package.

This controller knows nothing about the arm either, but unlike the TDE laws it has no
estimate of the dynamics at all: gravity, inertia and friction are fought by the feedback
alone, so it needs gains tuned on the robot (see :data:`TUNED_GAINS` and
``benchmarks/baseline_tuning.py``) and an integrator to hold the arm against gravity.

One addition to what JTC does: :meth:`PidEffortController.reset` seeds ``i_term`` with the
holding torque ``tau0`` the robot reports, so that the first command (on the reference, at
rest) equals it and the arm does not sag while the integrator winds up from zero, which is
what a freshly activated JTC does. It gives the PID the same fair start as the seeded TDE.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.checks import check_joints, check_vector
from tde_fuzzy_controller.core.signals import ControllerOutputs

__all__ = ['PAPER_KD', 'PAPER_KP', 'PidConfig', 'PidEffortController', 'TUNED_GAINS']

#: Gains of the paper's desired error dynamics e'' + KD e' + KP e = 0 (1/s^2, 1/s): the
#: sliding variable s of every controller is computed with them, so that s is comparable.
PAPER_KP = (100.0, 100.0, 100.0)
PAPER_KD = (20.0, 20.0, 20.0)

#: PID gains tuned on the simulated AT2 by ``benchmarks/baseline_tuning.py`` (waist,
#: shoulder, elbow). Per joint P = J wn^2, D = 2 zeta J wn and I = P wn / rho, with J the
#: joint's largest inertia M_jj along the protocol (at q = 0 with 3 kg: 1.736, 1.630,
#: 0.483 kg m^2). Chosen per joint from a grid (wn 20..120 rad/s, zeta 0.7/1.0, rho 2/4/8)
#: as the smallest maximum tracking error over the paper's 20 s protocol with 0 and 3 kg
#: among the candidates that ran stable, never saturated, chattered no more than TDC and
#: keep gain margin >= 2 and phase margin >= 45 deg at every inertia of the protocol:
#: wn = 80 / 80 / 90 rad/s, zeta = 0.7 / 1.0 / 1.0, rho = 2. Max error with them
#: 0.027 / 0.028 / 0.034 deg (3 kg), margins 3.1 / 3.0 / 3.1 and 45 / 47 / 47 deg.
#: i_clamp is half the effort limit: it covers what the integrator has to hold (gravity with
#: 3 kg plus stiction, 34.5 N m on the shoulder, 13.6 N m on the elbow) and leaves the other
#: half to P and D.
TUNED_GAINS = {
    'p': (11110.7, 10432.3, 3909.2),
    'i': (444428.8, 417292.8, 175913.8),
    'd': (194.44, 260.81, 86.87),
    'i_clamp': (38.0, 38.0, 19.0),
}


@dataclass(frozen=True)
class PidConfig:
    """
    Gains and limits of the JTC-style PID, per joint (JTC's ``gains.<joint>.*``).

    The defaults are the gains tuned on the simulated AT2 (:data:`TUNED_GAINS`).

    Attributes
    ----------
    joints : tuple of str
        Joint names; the order of every per-joint tuple.
    p : tuple of float
        Proportional gain, N m/rad.
    i : tuple of float
        Integral gain, N m/(rad s).
    d : tuple of float
        Derivative gain on de = dq_d - dq, N m s/rad.
    i_clamp : tuple of float
        Bound of the integral term, N m (JTC's ``i_clamp``: i_min = -i_clamp,
        i_max = i_clamp).
    ff_velocity_scale : tuple of float
        Velocity feed-forward, N m s/rad: ``ff_velocity_scale * dq_d`` is added to the
        command (JTC's default 0).
    antiwindup : bool
        True: the accumulated integral term is clamped (control_toolbox ``antiwindup``);
        False: only its contribution to the command is clamped.
    effort_limits : tuple of float
        Symmetric torque limits, N m; the command is clipped to them.
    sliding_kp, sliding_kd : tuple of float
        KP, KD with which the comparison signal s is computed (the paper's 100 and 20);
        they do not act on the torque.

    """

    joints: tuple[str, ...] = ('waist', 'shoulder', 'elbow')
    p: tuple[float, ...] = TUNED_GAINS['p']
    i: tuple[float, ...] = TUNED_GAINS['i']
    d: tuple[float, ...] = TUNED_GAINS['d']
    i_clamp: tuple[float, ...] = TUNED_GAINS['i_clamp']
    ff_velocity_scale: tuple[float, ...] = (0.0, 0.0, 0.0)
    antiwindup: bool = True
    effort_limits: tuple[float, ...] = (76.0, 76.0, 38.0)
    sliding_kp: tuple[float, ...] = PAPER_KP
    sliding_kd: tuple[float, ...] = PAPER_KD

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return len(self.joints)

    def validate(self) -> None:
        """
        Check every field.

        Raises
        ------
        ValueError
            Naming the first invalid field, e.g. ``i_clamp[1] = -1.0: must be >= 0.0``.

        """
        n = check_joints(self.joints)
        for name in ('p', 'i', 'd', 'i_clamp', 'ff_velocity_scale', 'sliding_kp',
                     'sliding_kd'):
            check_vector(name, getattr(self, name), n)
        check_vector('effort_limits', self.effort_limits, n, strict=True)
        if not isinstance(self.antiwindup, (bool, np.bool_)):
            raise ValueError(f'antiwindup = {self.antiwindup!r}: must be a bool')


class _PidSetup:
    """The arrays a PID step reads, built once from a validated configuration."""

    def __init__(self, config: PidConfig):
        config.validate()
        self.config = config
        self.p = np.array(config.p, dtype=float)
        self.i = np.array(config.i, dtype=float)
        self.d = np.array(config.d, dtype=float)
        self.i_max = np.array(config.i_clamp, dtype=float)
        self.i_min = -self.i_max
        self.ff = np.array(config.ff_velocity_scale, dtype=float)
        self.antiwindup = bool(config.antiwindup)
        self.limits = np.array(config.effort_limits, dtype=float)
        self.neg_limits = -self.limits
        self.sliding_kp = np.array(config.sliding_kp, dtype=float)
        self.sliding_kd = np.array(config.sliding_kd, dtype=float)


class PidEffortController(ControllerOutputs):
    """
    BASELINE: JTC's per-joint PID on effort, with the interface of ``TdeController``.

    ``reset(q0, tau0)`` at activation, then ``step(q, dt, q_d, dq_d, ddq_d)`` per sample.
    After each step these attributes hold one value per joint (arrays overwritten in
    place):

    - ``e``, ``de`` (rad, rad/s): q_d - q and dq_d - dq; ``dq`` (rad/s) the backward
      difference of the positions, as JTC gets it from a robot that measures positions only;
    - ``ddq_prev`` (rad/s^2): eq. (18), reported for comparison, not used;
    - ``s`` (rad/s): the paper's integral sliding variable with ``sliding_kp``/``sliding_kd``,
      computed as ``TdeController`` does; it does not act on the torque;
    - ``tde`` (N m): 0, there is no estimate of the dynamics;
    - ``injection`` (N m): the whole PID + feed-forward torque;
    - ``compensator`` (N m): 0;
    - ``p_term``, ``i_term``, ``d_term``, ``ff_term`` (N m): its parts (``i_term`` as added
      to the command, i.e. after the clamp);
    - ``effort_unsaturated``, ``effort`` (N m), ``saturated`` (bool): before and after
      clipping to the effort limits.

    ``configure(config)`` swaps in new gains, picked up at the next step; the integral is
    kept as a torque, so changing I is bumpless.
    """

    def __init__(self, config: PidConfig | None = None):
        self._setup = _PidSetup(PidConfig() if config is None else config)
        n = self._setup.config.n
        ControllerOutputs.__init__(self, n)
        self._i_acc = np.zeros(n)    # accumulated integral term, N m
        self.p_term = np.zeros(n)
        self.i_term = np.zeros(n)
        self.d_term = np.zeros(n)
        self.ff_term = np.zeros(n)

    @property
    def config(self) -> PidConfig:
        """Return the configuration in use."""
        return self._setup.config

    def configure(self, config: PidConfig) -> None:
        """Validate ``config`` and use it from the next step on (ValueError if invalid)."""
        setup = _PidSetup(config)
        if setup.config.n != self._setup.config.n:
            raise ValueError(f'joints: expected {self._setup.config.n} joints, '
                             f'got {setup.config.n}')
        self._setup = setup

    def reset(self, q0: Sequence[float], tau0: Sequence[float] | None = None,
              dq0: Sequence[float] | None = None, period: float = 0.0) -> None:
        """
        Activate at rest at ``q0`` (rad), seeding the integral term with ``tau0`` (N m).

        The history is filled with ``q0`` (first velocity zero). The integral term starts
        at ``tau0`` clipped to the integral clamp, so that the first command on a reference
        starting at ``q0`` at rest equals ``tau0``: the arm is held from the first sample.
        JTC itself starts the integral at zero (``tau0=None``) and the arm sags under
        gravity until it has wound up; the seed is our addition for a fair comparison with
        the seeded TDE laws. Choose ``i_clamp`` above the holding torque or the seed is
        cut. ``dq0`` and ``period``: a moving start, as :meth:`MeasuredSignals.reset`.
        """
        setup = self._setup
        self._signals.reset(q0, dq0, period)
        if tau0 is None:
            self._i_acc[:] = 0.0
        else:
            np.clip(np.asarray(tau0, dtype=float), setup.i_min, setup.i_max, out=self._i_acc)

    def step(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
             ddq_d: np.ndarray) -> np.ndarray:
        """
        Compute the torque for the sample ``q`` (rad) taken ``dt`` > 0 s after the last one.

        ``q_d``, ``dq_d`` are the reference at this sample; ``ddq_d`` is accepted for the
        common interface and not used (JTC's PID has no acceleration feed-forward). Returns
        ``effort`` (N m, clipped to the limits); the array is owned by the controller.
        """
        setup = self._setup
        sig = self._signals
        sig.update(q, dt, q_d, dq_d, setup.sliding_kp, setup.sliding_kd)
        np.multiply(setup.p, sig.e, out=self.p_term)
        np.multiply(setup.d, sig.de, out=self.d_term)
        np.multiply(setup.ff, dq_d, out=self.ff_term)
        # control_toolbox: the term integrates I e dt (current error, rectangle rule).
        self._i_acc += setup.i * sig.e * dt
        if setup.antiwindup:
            np.clip(self._i_acc, setup.i_min, setup.i_max, out=self._i_acc)
        np.clip(self._i_acc, setup.i_min, setup.i_max, out=self.i_term)
        np.add(self.p_term, self.i_term, out=self.injection)
        self.injection += self.d_term
        self.injection += self.ff_term
        self.effort_unsaturated[:] = self.injection
        np.clip(self.effort_unsaturated, setup.neg_limits, setup.limits, out=self.effort)
        np.not_equal(self.effort, self.effort_unsaturated, out=self.saturated)
        return self.effort
