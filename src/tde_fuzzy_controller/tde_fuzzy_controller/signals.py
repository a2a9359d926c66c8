"""
The signals every controller derives from the position samples, ROS-free.

One implementation for the TDE controller and the baselines, so that the recorder sees the
same quantities whatever the law.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ['ControllerOutputs', 'MeasuredSignals']


class MeasuredSignals:
    """
    The signals every controller of the package derives from the position samples.

    ``dq`` by the backward difference of the positions, ``ddq_prev`` by eq. (18), the central
    second difference at t - L, on unequal intervals (the TDE part uses it; the baselines
    only report it), ``e = q_d - q``, ``de = dq_d - dq`` and the integral sliding variable of
    eq. (14) ``s = de - de(0) + KD (e - e(0)) + KP * integral(e)`` (trapezoidal, without
    differentiating ``de``), for given KP and KD.
    """

    def __init__(self, n: int):
        self._q1 = np.zeros(n)       # q at t - L
        self._q2 = np.zeros(n)       # q at t - 2L
        self._dt1 = 0.0              # interval between t - 2L and t - L, s
        self._e0 = np.zeros(n)
        self._de0 = np.zeros(n)
        self._e_int = np.zeros(n)    # integral of e, rad s
        self._e1 = np.zeros(n)       # e at t - L
        self._tmp = np.zeros(n)
        self._fresh = True
        self.e = np.zeros(n)
        self.de = np.zeros(n)
        self.dq = np.zeros(n)
        self.ddq_prev = np.zeros(n)
        self.s = np.zeros(n)

    def reset(self, q0: Sequence[float]) -> None:
        """Assume the arm at rest at ``q0``: the history is filled with it."""
        self._q1[:] = q0
        self._q2[:] = q0
        self._dt1 = 0.0
        self._e_int[:] = 0.0
        self._fresh = True

    def update(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
               kp: np.ndarray, kd: np.ndarray) -> None:
        """Compute the signals of the sample ``q`` taken ``dt`` s after the previous one."""
        dt1 = self._dt1 if self._dt1 > 0.0 else dt
        np.subtract(q, self._q1, out=self.dq)
        self.dq /= dt
        np.subtract(self._q1, self._q2, out=self._tmp)
        self._tmp /= dt1
        np.subtract(self.dq, self._tmp, out=self.ddq_prev)
        self.ddq_prev *= 2.0 / (dt + dt1)
        np.subtract(q_d, q, out=self.e)
        np.subtract(dq_d, self.dq, out=self.de)
        if self._fresh:
            self._e0[:] = self.e
            self._de0[:] = self.de
            self._fresh = False
        else:
            self._e_int += 0.5 * dt * (self.e + self._e1)
        self.s[:] = self.de - self._de0 + kd * (self.e - self._e0) + kp * self._e_int
        self._q2[:] = self._q1
        self._q1[:] = q
        self._dt1 = dt
        self._e1[:] = self.e


class ControllerOutputs:
    """
    The per-joint arrays every controller of the package exposes after each step.

    The common interface of the TDE controller and the baselines, which the node and the
    recorder read alike: the measured signals ``e``, ``de``, ``dq``, ``ddq_prev``, ``s`` (the
    arrays of :class:`MeasuredSignals` itself, in ``_signals``) and the torque parts
    ``tde``, ``injection``, ``compensator``, ``effort_unsaturated``, ``effort`` (N m) and
    ``saturated`` (bool), all overwritten in place by each step.
    """

    def __init__(self, n: int):
        self._signals = MeasuredSignals(n)
        self.e = self._signals.e
        self.de = self._signals.de
        self.dq = self._signals.dq
        self.ddq_prev = self._signals.ddq_prev
        self.s = self._signals.s
        self.tde = np.zeros(n)
        self.injection = np.zeros(n)
        self.compensator = np.zeros(n)
        self.effort_unsaturated = np.zeros(n)
        self.effort = np.zeros(n)
        self.saturated = np.zeros(n, dtype=bool)
