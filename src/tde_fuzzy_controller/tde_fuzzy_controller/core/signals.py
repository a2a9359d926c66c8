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

    Anti-windup, opt-in per call (``excess`` of :meth:`update`): conditional integration. On
    a joint whose previous torque was clipped, e is not integrated when that would push the
    torque further into saturation, i.e. when sign(e) == sign(effort_unsaturated - effort)
    of that step. Otherwise the integral, and with it s, grows without bound while the
    motors cannot follow, and the arm overshoots once they can again.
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
        self._inc = np.zeros(n)      # trapezoid increment of the integral
        self._integrate = np.ones(n, dtype=bool)
        self._fresh = True
        self.e = np.zeros(n)
        self.de = np.zeros(n)
        self.dq = np.zeros(n)
        self.ddq_prev = np.zeros(n)
        self.s = np.zeros(n)

    @property
    def integral(self) -> np.ndarray:
        """Return the integral of e so far, rad s (the array itself: read, do not write)."""
        return self._e_int

    def reset(self, q0: Sequence[float], dq0: Sequence[float] | None = None,
              period: float = 0.0) -> None:
        """
        Start the history at ``q0`` (rad): at rest, or moving at ``dq0`` (rad/s).

        With ``dq0`` and the sample ``period`` (s) the two past samples are put on a line of
        that slope (q0 - dq0 L, q0 - 2 dq0 L), so the first velocity is ``dq0`` and the first
        past acceleration zero: an arm that is re-activated while it moves (a restarted
        controller) sees no phantom acceleration, which would make the TDE part jump by
        Mbar dq0 / L and saturate.
        """
        self._q1[:] = q0
        self._q2[:] = q0
        self._dt1 = 0.0
        if dq0 is not None and period > 0.0:
            self._q1 -= period * np.asarray(dq0, dtype=float)
            self._q2 -= 2.0 * period * np.asarray(dq0, dtype=float)
            self._dt1 = period
        self._e_int[:] = 0.0
        self._fresh = True

    def update(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
               kp: np.ndarray, kd: np.ndarray, excess: np.ndarray | None = None) -> None:
        """
        Compute the signals of the sample ``q`` taken ``dt`` s after the previous one.

        ``excess``: None (plain integration, the baselines' default), or the previous
        step's ``effort_unsaturated - effort`` per joint, N m (nonzero where it was clipped):
        e is then not integrated where ``e * excess > 0`` (conditional anti-windup).
        """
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
            inc = self._inc
            np.add(self.e, self._e1, out=inc)
            inc *= 0.5 * dt   # the same operations as 0.5 * dt * (e + e1): bit-identical
            if excess is None:
                self._e_int += inc
            else:
                integrate = self._integrate
                np.multiply(excess, self.e, out=self._tmp)
                np.less_equal(self._tmp, 0.0, out=integrate)
                np.add(self._e_int, inc, out=self._e_int, where=integrate)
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
