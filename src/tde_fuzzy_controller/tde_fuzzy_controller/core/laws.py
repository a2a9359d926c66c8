"""
Time-delay-estimation control laws, ROS-free.

Every law of the paper has the form of eq. (17)::

    tau = [tau(t-L) - Mbar ddq(t-L)]            TDE part: cancels the unknown dynamics
        + Mbar (ddq_d + KD de + KP e)           injection of the desired error dynamics
        + Mbar K c(s)                           compensator on the integral sliding variable

and the laws differ only in the compensator c. Plain TDC (Hsia, eq. 9) has c = 0. The
controller sees only joint positions, its own past torques and its parameters: no model.

Measured signals come from the position samples alone: dq by a backward difference and the
past acceleration ddq(t-L) by eq. (18), the central second difference, written for unequal
sample intervals so that a late sample does not corrupt the estimate.

Saturation: the torque is clipped to the effort limits, and the TDE remembers the clipped
torque, so its part does not wind up. The one integrator, integral(e) in s, is protected by
conditional integration while saturated (:class:`~.signals.MeasuredSignals`, ``anti_windup``
of :class:`LawSetup`, on by default).

At rest: while a joint's reference is at rest (dq_d = ddq_d = 0), s is shaped so that the
compensator does not hunt against stiction (:mod:`.rest`, ``rest`` of :class:`LawSetup`, on
by default; off, the paper's law).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core import native
from tde_fuzzy_controller.core.compensators import Compensator, make_compensator
from tde_fuzzy_controller.core.config import BASELINES, ControllerConfig
from tde_fuzzy_controller.core.rest import AT2_DEADBAND, BreakawayPull, RestConfig
from tde_fuzzy_controller.fuzzy import MamdaniFis
from tde_fuzzy_controller.core.signals import clip_ufunc, ControllerOutputs, floats

__all__ = ['LawSetup', 'TdeController']


class LawSetup:
    """
    Everything a control step reads, derived once from a validated configuration.

    Building it validates the configuration and builds the compensator (the FIS tables for
    ``tde_fuzzy``), so it is done off the control path; the controller then picks the new
    setup up at its next step, in one assignment.

    ``anti_windup``: integral(e) of s is not integrated on a joint whose previous torque was
    clipped when that would push further into saturation (see
    :class:`~.signals.MeasuredSignals`); False: plain integration, as the paper writes s.

    ``rest``: the shaping of s while the reference is at rest (:mod:`.rest`); None: the
    quiet hold with the default dead band on every joint; ``rest.quiet`` False: the paper's
    s at rest too.
    """

    def __init__(self, config: ControllerConfig, anti_windup: bool = True,
                 rest: RestConfig | None = None):
        config.validate()
        if rest is None:
            rest = RestConfig(deadband=(AT2_DEADBAND,) * config.n)
        rest.validate(config.n)
        self.config = config
        self.anti_windup = bool(anti_windup)
        self.rest = rest
        self.deadband = np.array(rest.deadband if rest.quiet else [0.0] * config.n, dtype=float)
        self.kp = np.array(config.kp, dtype=float)
        self.kd = np.array(config.kd, dtype=float)
        self.m_bar = np.array(config.m_bar, dtype=float)
        self.m_bar_k = self.m_bar * np.array(config.k, dtype=float)
        self.limits = np.array(config.effort_limits, dtype=float)
        self.neg_limits = -self.limits
        # The FIS is built (and its stability condition checked) whatever the law, so that
        # every accepted configuration holds a valid FIS and a switch to tde_fuzzy is cheap.
        try:
            self.fis = MamdaniFis(config.fis)
        except ValueError as err:
            text = str(err)
            raise ValueError(text if text.startswith('fis') else f'fis: {text}') from None
        # A baseline runs instead of the TDE controller; the TDE setup then carries no
        # compensator (the node keeps it ready for a switch back).
        law = 'tdc' if config.law in BASELINES else config.law
        self.compensator: Compensator = make_compensator(law, config.gamma, self.fis)
        self.switch_time = float(config.law_switch_time)
        # The breakaway pull of the quiet hold raises the compensator's torque: laws with a
        # compensator only (TDC has none), N m/s and N m per joint.
        self.pull = (rest.quiet and rest.pull_rate > 0.0 and rest.pull_limit > 0.0
                     and self.compensator.law != 'tdc')
        self.pull_rate = rest.pull_rate * self.limits
        self.pull_cap = rest.pull_limit * self.limits
        # What the step on floats (signals.SCALAR_JOINTS) reads, as lists, converted once.
        arrays = (self.kp, self.kd, self.m_bar, self.m_bar_k, self.neg_limits, self.limits,
                  self.deadband)
        self.values = tuple(a.tolist() for a in arrays)


class TdeController(ControllerOutputs):
    """
    Stateful TDE controller: build once, ``reset`` at activation, then ``step``.

    After each step the parts of the torque and the signals behind them are available as
    attributes (arrays of one value per joint, overwritten in place by the next step):
    ``e``, ``de`` (rad, rad/s), ``dq``, ``ddq_prev`` (rad/s, rad/s^2), ``s`` (rad/s),
    ``tde``, ``injection``, ``compensator``, ``effort_unsaturated``, ``effort`` (N m) and
    ``saturated`` (bool).

    Changing the setup while running is bumpless: s depends on the errors (and, with
    anti-windup, on which joints were saturated), not on the law, so it simply continues;
    the compensator torque Mbar K c(s) is cross-faded linearly from the old setup's to the
    new one's over ``law_switch_time`` seconds, and the TDE and injection parts are
    continuous anyway.
    """

    def __init__(self, config: ControllerConfig | LawSetup):
        setup = config if isinstance(config, LawSetup) else LawSetup(config)
        n = setup.config.n
        self.setup = setup           # the node swaps in a new LawSetup here
        self._active = setup         # the setup the last step used
        self._fade_from: LawSetup | None = None
        self._fade_elapsed = 0.0
        # The torque commanded at t - L and effort_unsaturated - effort of the last step, N m
        # (the rows of one array: the step on floats writes them in one call).
        self._memory = np.zeros((2, n))
        self._memory_flat = self._memory.reshape(-1)
        self._tau1, self._excess = self._memory
        # dq, ddq(t-L) (eq. 18), e, de, s and the torque parts: the common output arrays.
        ControllerOutputs.__init__(self, n)
        self._c = np.zeros(n)
        self._c_old = np.zeros(n)
        self._at_rest = np.zeros(n, dtype=bool)   # reference at rest at this step
        self._still = np.zeros(n, dtype=bool)
        self._pull = BreakawayPull(n)
        # The step on floats in C, on the arrays above (native.py); None: the Python code.
        ext = native.step3()
        self._native = ext.Step3(self) if ext is not None and self._signals._scalar else None

    @property
    def config(self) -> ControllerConfig:
        """Return the configuration of the current setup."""
        return self.setup.config

    def reset(self, q0: Sequence[float], tau0: Sequence[float] | None = None,
              dq0: Sequence[float] | None = None, period: float = 0.0) -> None:
        """
        Activate at ``q0`` (rad) with ``tau0`` (N m) as the torque of t - L.

        Without ``dq0`` the arm is assumed at rest: the position history is filled with
        ``q0``, so the first velocity and past acceleration are zero; with ``dq0`` (rad/s,
        e.g. the velocity the robot reports) and the sample ``period`` the history moves
        at that velocity (see :meth:`MeasuredSignals.reset`). ``tau0`` seeds the TDE: the
        torque that acts on the arm there (for example the effort the robot reports) makes
        the first TDE estimate exact; zero makes the arm sag under gravity until the TDE
        catches up.
        """
        self._signals.reset(q0, dq0, period)
        self._excess[:] = 0.0
        self._tau1[:] = 0.0 if tau0 is None else tau0
        self._active = self.setup
        self._fade_from = None
        self._pull.reset()

    def step(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
             ddq_d: np.ndarray) -> np.ndarray:
        """
        Compute the torque for the sample ``q`` (rad) taken ``dt`` s after the previous one.

        ``q_d``, ``dq_d``, ``ddq_d`` are the reference at this sample. Returns ``effort``
        (N m, clipped to the effort limits); the array is owned by the controller.
        """
        setup = self.setup  # read once: the whole step uses one consistent setup
        if setup is not self._active:
            self._fade_from = self._active
            self._fade_elapsed = 0.0
            self._active = setup
        if self._signals._scalar and dt > 0.0:
            # The C step, but not while a cross-fade runs (rare; the Python step does it).
            if self._native is not None and self._fade_from is None:
                effort = self._native.step(setup, q, dt, q_d, dq_d, ddq_d)
                if effort is not None:   # None: an input is no float64 array of n
                    return effort
            return self._step_values(setup, q, dt, q_d, dq_d, ddq_d)
        kp = setup.kp
        kd = setup.kd
        m_bar = setup.m_bar
        at_rest = None
        if setup.rest.quiet:
            at_rest = self._at_rest
            np.equal(dq_d, 0.0, out=at_rest)
            np.equal(ddq_d, 0.0, out=self._still)
            at_rest &= self._still
        self._signals.update(q, dt, q_d, dq_d, kp, kd,
                             self._excess if setup.anti_windup else None,
                             at_rest, setup.deadband, setup.rest.fade_time)

        np.multiply(m_bar, self.ddq_prev, out=self.tde)
        np.subtract(self._tau1, self.tde, out=self.tde)
        self.injection[:] = m_bar * (ddq_d + kd * self.de + kp * self.e)
        self._compensate(setup, dt)
        if setup.pull:
            self._pull.apply(self.compensator, at_rest, self.e, self.dq, setup.deadband, dt,
                             setup.pull_rate, setup.pull_cap, setup.rest.stuck_time)
        np.add(self.tde, self.injection, out=self.effort_unsaturated)
        self.effort_unsaturated += self.compensator

        clip_ufunc(self.effort_unsaturated, setup.neg_limits, setup.limits, out=self.effort)
        np.not_equal(self.effort, self.effort_unsaturated, out=self.saturated)
        np.subtract(self.effort_unsaturated, self.effort, out=self._excess)

        # The TDE needs the torque that really acted, so it remembers the clipped one.
        self._tau1[:] = self.effort
        return self.effort

    def _step_values(self, setup: LawSetup, q, dt: float, q_d, dq_d, ddq_d) -> np.ndarray:
        """
        Do :meth:`step` on Python floats, ``dt`` > 0: the same operations, per joint.

        The reference of the C step (``_step3.c``), and the step of the fallback, of a
        cross-fade and of inputs that are not float64 arrays.
        """
        kp, kd, m_bar, m_bar_k, neg_limits, limits, deadband = setup.values
        dq_d = floats(dq_d)
        ddq_d = floats(ddq_d)
        rest = None
        if setup.rest.quiet:
            rest = [v == 0.0 and a == 0.0 for v, a in zip(dq_d, ddq_d)]
        tau1, excess = self._memory.tolist()
        e, de, dq, ddq_prev, _ = self._signals.update_values(
            floats(q), dt, floats(q_d), dq_d, kp, kd, excess if setup.anti_windup else None,
            rest, deadband, setup.rest.fade_time)
        tde, injection = [], []
        for t1, m, a, a_d, d, v, p, x in zip(tau1, m_bar, ddq_prev, ddq_d, kd, de, kp, e):
            tde.append(t1 - m * a)
            injection.append(m * (a_d + d * v + p * x))
        # c(s) of the s just written (TDE-TSM's power by numpy, as the numpy path).
        c = setup.compensator.evaluate_list(self.s, self._c)
        compensator = [k * c_i for k, c_i in zip(m_bar_k, c)]
        alpha = self._fade_alpha(setup, dt)
        if alpha is not None:
            old = self._fade_from
            c = old.compensator.evaluate_list(self.s, self._c_old)
            compensator = [c_new * alpha + (c_old * k) * (1.0 - alpha) for c_new, c_old, k in
                           zip(compensator, c, old.values[3])]
        if setup.pull:
            self._pull.apply_values(compensator, rest, e, dq, deadband, dt, setup.pull_rate,
                                    setup.pull_cap, setup.rest.stuck_time)
        unsaturated, effort, saturated, excess = [], [], [], []
        for a, b, c, lo, hi in zip(tde, injection, compensator, neg_limits, limits):
            u = a + b + c
            # min(max()) is the clip ufunc here: NaN kept, and a tie returns an equal value
            # (the limits are > 0, so no signed zero is at stake).
            f = min(max(u, lo), hi)
            unsaturated.append(u)
            effort.append(f)
            saturated.append(u != f)
            excess.append(u - f)
        self._parts_flat[:] = tde + injection + compensator + unsaturated + effort
        self.saturated[:] = saturated
        # The TDE needs the torque that really acted, so it remembers the clipped one.
        self._memory_flat[:] = effort + excess   # tau(t - L), excess
        return self.effort

    def _fade_alpha(self, setup: LawSetup, dt: float) -> float | None:
        """Advance a cross-fade by ``dt``; return the new setup's weight, None if none."""
        if self._fade_from is None:
            return None
        self._fade_elapsed += dt
        alpha = self._fade_elapsed / setup.switch_time if setup.switch_time > 0.0 else 1.0
        if alpha >= 1.0:
            self._fade_from = None
            return None
        return alpha

    def _compensate(self, setup: LawSetup, dt: float) -> None:
        """Write Mbar K c(s) into ``self.compensator``, cross-faded after a setup change."""
        setup.compensator.evaluate(self.s, self._c)
        np.multiply(setup.m_bar_k, self._c, out=self.compensator)
        alpha = self._fade_alpha(setup, dt)
        if alpha is None:
            return
        old = self._fade_from
        old.compensator.evaluate(self.s, self._c_old)
        self._c_old *= old.m_bar_k
        self.compensator *= alpha
        self._c_old *= 1.0 - alpha
        self.compensator += self._c_old
