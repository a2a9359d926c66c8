"""
The signals every controller derives from the position samples, ROS-free.

One implementation for the TDE controller and the baselines, so that the recorder sees the
same quantities whatever the law.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

# numpy's clip ufunc itself: np.clip calls the same ufunc through a Python wrapper that
# costs ~4 us per call on 3 values (measured); the results are the same to the bit.
try:
    from numpy._core.umath import clip as clip_ufunc   # numpy >= 2
except ImportError:   # numpy 1.x
    from numpy.core.umath import clip as clip_ufunc

__all__ = ['ControllerOutputs', 'MeasuredSignals', 'SCALAR_JOINTS', 'clip_ufunc', 'floats']

#: Up to this many joints (the paper's arm) the per-step signals, the TDE law and the
#: breakaway pull run on plain Python floats: on 3 values a numpy call costs ~0.5-1 us and a
#: float operation ~0.03 us, so the step takes about half the time (measured). Above it,
#: the numpy path (the 7-joint presets). Both paths do the same IEEE operations (+ - * /,
#: comparisons; math.exp as before) in the same order, so their results are the same to
#: the bit; what could differ stays numpy on both: np.power (SIMD, not libm's pow) and the
#: pull's lift (np.maximum's signed zeros). Only abs and sign (TDE-TSM) are written on
#: floats, by np.abs's and np.sign's definitions. tde_experiments' test_bit_identical.py
#: checks whole runs against the code before the split, and the two paths against each other.
#: Where it is built, the C extension (native.py, _step3.c) does the TDE controller's step
#: on floats, the same operations again; the float code here is its reference and fallback.
SCALAR_JOINTS = 3


def floats(x) -> list:
    """Return ``x`` (an array or a sequence, one value per joint) as Python floats."""
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x.tolist()
    return np.asarray(x, dtype=float).tolist()


def per_joint(x, n: int) -> list:
    """Return ``x`` (one value, or one per joint) as ``n`` Python floats, as numpy broadcasts."""
    a = np.asarray(x, dtype=float)
    return a.tolist() if a.ndim else [float(a)] * n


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

    Quiet hold, opt-in per call (``at_rest``, ``deadband``, ``fade_time`` of :meth:`update`;
    the reasons in :mod:`.rest`): on a joint whose reference is at rest, s sees 0 instead
    of an error ``|e| <= deadband`` (a dead zone), and integral(e), e(0) and de(0) fade
    with the time constant ``fade_time``; where a joint enters or leaves the rest, e(0)
    moves by the part of e the dead zone hides, so that s is continuous there.
    """

    def __init__(self, n: int):
        self._scalar = n <= SCALAR_JOINTS   # update on floats (see SCALAR_JOINTS)
        # The state and the outputs are the rows of two arrays, which the update on floats
        # reads and writes in one call each (the numpy path works on the rows).
        self._state = np.zeros((6, n))
        self._state_flat = self._state.reshape(-1)
        # q at t - L, q at t - 2L, e(0), de(0), the integral of e (rad s), e at t - L
        self._q1, self._q2, self._e0, self._de0, self._e_int, self._e1 = self._state
        self._dt1 = 0.0              # interval between t - 2L and t - L, s
        self._tmp = np.zeros(n)
        self._inc = np.zeros(n)      # trapezoid increment of the integral
        self._integrate = np.ones(n, dtype=bool)
        self._es = np.zeros(n)       # the error s sees: e, or e through the dead zone
        self._hidden = np.zeros(n)   # the part of e the dead zone hides from s
        self._rest = np.zeros(n, dtype=bool)     # joints shaped at the last step
        self._never = np.zeros(n, dtype=bool)    # at_rest None: no joint at rest
        self._mask = np.zeros(n, dtype=bool)     # scratch
        self._fresh = True
        self._outputs = np.zeros((5, n))
        self._outputs_flat = self._outputs.reshape(-1)
        self.e, self.de, self.dq, self.ddq_prev, self.s = self._outputs

    @property
    def integral(self) -> np.ndarray:
        """
        Return the integral of e so far, rad s (the array itself: read, do not write).

        At rest (``at_rest`` of :meth:`update`) it is the leaky integral of the dead-zoned e.
        """
        return self._e_int

    @property
    def at_rest(self) -> np.ndarray:
        """Return which joints the last step shaped as at rest (read, do not write)."""
        return self._rest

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
        self._rest[:] = False
        self._fresh = True

    def update(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
               kp: np.ndarray, kd: np.ndarray, excess: np.ndarray | None = None,
               at_rest: np.ndarray | None = None, deadband: np.ndarray | float = 0.0,
               fade_time: float = 0.0) -> None:
        """
        Compute the signals of the sample ``q`` taken ``dt`` s after the previous one.

        ``excess``: None (plain integration, the baselines' default), or the previous
        step's ``effort_unsaturated - effort`` per joint, N m (nonzero where it was clipped):
        e is then not integrated where ``e * excess > 0`` (conditional anti-windup).

        ``at_rest``: None (no joint at rest: the paper's s), or per joint whether its
        reference is at rest; those joints are shaped with ``deadband`` (rad, per joint)
        and ``fade_time`` (s; 0: no memory at all) as the class describes.
        """
        if self._scalar and dt > 0.0:   # dt > 0: no division by zero on floats
            n = len(self.e)
            self.update_values(floats(q), dt, floats(q_d), floats(dq_d), per_joint(kp, n),
                               per_joint(kd, n), None if excess is None else floats(excess),
                               None if at_rest is None else at_rest.tolist(),
                               per_joint(deadband, n), fade_time)
            return
        dt1 = self._dt1 if self._dt1 > 0.0 else dt
        np.subtract(q, self._q1, out=self.dq)
        self.dq /= dt
        np.subtract(self._q1, self._q2, out=self._tmp)
        self._tmp /= dt1
        np.subtract(self.dq, self._tmp, out=self.ddq_prev)
        self.ddq_prev *= 2.0 / (dt + dt1)
        np.subtract(q_d, q, out=self.e)
        np.subtract(dq_d, self.dq, out=self.de)
        rest = self._never if at_rest is None else at_rest
        es = self._es
        es[:] = self.e
        # any() of the lists: the arrays' .any() costs ~1.3 us each on 3 values (measured).
        if any(rest.tolist()) or any(self._rest.tolist()):
            self._at_rest(rest, deadband, 0.0 if self._fresh else dt, fade_time)
        if self._fresh:
            self._e0[:] = es
            self._de0[:] = self.de
            self._fresh = False
        else:
            inc = self._inc
            np.add(es, self._e1, out=inc)
            inc *= 0.5 * dt   # the same operations as 0.5 * dt * (e + e1): bit-identical
            if excess is None:
                self._e_int += inc
            else:
                integrate = self._integrate
                np.multiply(excess, self.e, out=self._tmp)
                np.less_equal(self._tmp, 0.0, out=integrate)
                np.add(self._e_int, inc, out=self._e_int, where=integrate)
        self.s[:] = self.de - self._de0 + kd * (es - self._e0) + kp * self._e_int
        self._q2[:] = self._q1
        self._q1[:] = q
        self._dt1 = dt
        self._e1[:] = es
        self._rest[:] = rest

    def update_values(self, q: list, dt: float, q_d: list, dq_d: list, kp: list, kd: list,
                      excess: list | None, at_rest: list | None, deadband: list,
                      fade_time: float) -> tuple[list, list, list, list, list]:
        """
        Do :meth:`update` on lists of floats, ``dt`` > 0 (up to :data:`SCALAR_JOINTS` joints).

        The same operations, joint by joint, as the numpy path of :meth:`update` and
        :meth:`_at_rest`. Returns e, de, dq, ddq_prev and s as lists (the arrays are written
        too).
        """
        n = len(q)
        dt1 = self._dt1 if self._dt1 > 0.0 else dt
        q1, q2, e0, de0, e_int, e1 = self._state.tolist()
        acc = 2.0 / (dt + dt1)
        dq, ddq, e, de = [], [], [], []   # one loop: a list comprehension each costs more
        for x, x1, x2, x_d, v_d in zip(q, q1, q2, q_d, dq_d):
            v = (x - x1) / dt
            dq.append(v)
            ddq.append((v - (x1 - x2) / dt1) * acc)
            e.append(x_d - x)
            de.append(v_d - v)
        rest = [False] * n if at_rest is None else at_rest
        was = self._rest.tolist()
        es = e
        if any(rest) or any(was):
            es = list(e)
            fade = None
            if not self._fresh:
                fade = math.exp(-dt / fade_time) if fade_time > 0.0 else 0.0
            for i in range(n):
                if fade is not None and rest[i] and was[i]:
                    e_int[i] *= fade
                    e0[i] *= fade
                    de0[i] *= fade
                hidden = e[i] * float(abs(e[i]) <= deadband[i])   # as e * mask in numpy
                if rest[i]:
                    es[i] -= hidden
                    if not was[i]:
                        e0[i] -= hidden
                elif was[i]:
                    e0[i] += hidden
        if self._fresh:
            e0 = list(es)
            de0 = list(de)
            self._fresh = False
        else:
            half = 0.5 * dt   # inc = (e + e1) * (0.5 dt), as the numpy path
            for i, (x, x1) in enumerate(zip(es, e1)):
                if excess is None or excess[i] * e[i] <= 0.0:
                    e_int[i] += (x + x1) * half
        s = [v - v0 + d * (x - x0) + p * i_e
             for v, v0, d, x, x0, p, i_e in zip(de, de0, kd, es, e0, kp, e_int)]
        self._outputs_flat[:] = e + de + dq + ddq + s   # the rows' order
        self._state_flat[:] = q + q1 + e0 + de0 + e_int + es   # q1 <- q, q2 <- q1, ...
        self._dt1 = dt
        if rest != was:
            self._rest[:] = rest
        return e, de, dq, ddq, s

    def _at_rest(self, rest: np.ndarray, deadband, dt: float, fade_time: float) -> None:
        """Fade the memory of s, apply the dead zone, re-anchor where the rest begins or ends."""
        mask = self._mask
        if dt > 0.0:
            # At rest the TDE integrates the residual already, and the integral's memory is
            # what carries a slip past the target: it fades, with the anchors, so that s
            # (and c(s)) go to zero without a step.
            fade = math.exp(-dt / fade_time) if fade_time > 0.0 else 0.0
            np.logical_and(rest, self._rest, out=mask)   # at rest since the last sample
            for state in (self._e_int, self._e0, self._de0):
                np.multiply(state, fade, out=state, where=mask)
        hidden = self._hidden
        np.abs(self.e, out=self._tmp)
        np.less_equal(self._tmp, deadband, out=mask)
        np.multiply(self.e, mask, out=hidden)      # e inside the band, else 0
        np.subtract(self._es, hidden, out=self._es, where=rest)
        # s = ... + KD (es - e(0)) keeps its value at this sample: e(0) moves with es.
        np.greater(rest, self._rest, out=mask)     # entering the rest
        np.subtract(self._e0, hidden, out=self._e0, where=mask)
        np.greater(self._rest, rest, out=mask)     # leaving it
        np.add(self._e0, hidden, out=self._e0, where=mask)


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
        # The rows of one array, written in one call by the TDE step on floats.
        self._parts = np.zeros((5, n))
        self._parts_flat = self._parts.reshape(-1)
        self.tde, self.injection, self.compensator, self.effort_unsaturated, self.effort = \
            self._parts
        self.saturated = np.zeros(n, dtype=bool)
