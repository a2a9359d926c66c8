"""
The quiet hold: how the integral sliding variable s is shaped while the reference is at rest.

Why. On a joint that static friction holds, q'' = 0, so the TDE part of the law is the last
torque and every law becomes an integrator of its other terms: per step
``tau = tau(t-L) + Mbar (KP e + K c(s))``. With c = 0 (TDC) that ramp is slow (Mbar KP e / L,
about 0.25 N m/s per encoder count here) and stiction holds the joint. With a compensator,
s = KD e + KP integral(e) grows as well while the joint is stuck, so the torque ramps ever
faster until it crosses the stiction band and the joint breaks loose. Then the torque is at
the breakaway level, above the kinetic friction, and the compensator drives s back to zero,
which, with the integral accumulated while stuck, asks for an error of the other sign: the
joint slips past the target, sticks on the other side and the cycle repeats mirrored, from
stiction to stiction (about +-8 N m on the waist and shoulder). The steeper c(s) is at
s = 0, the sooner it breaks loose and the smaller but faster the cycle (TDE-TSM, TDE-Fuzzy:
a few counts, several times a second); the linear TDE-IVF ramps slowly, stores a large
integral and swings by about 30 counts. At rest the integral is not needed: the TDE part
already integrates the residual.

What, per joint, while its reference is at rest (``dq_d = ddq_d = 0`` exactly):

- a dead zone: an error ``|e| <= deadband`` counts as zero in s (the target lies between
  two encoder counts, so the nearest counts are as good as it gets); a larger error enters
  s whole, so a joint left outside the band is pulled in by the law's own compensator;
- leakage: integral(e) and the anchors e(0), de(0) of s fade with the time constant
  ``fade_time``, so s, and with it c(s), goes to zero without a step, and a slip is not
  carried past the target by a stored integral; inside the band the law is TDC;
- re-anchoring: where a joint enters or leaves the rest, e(0) moves by the part of e the
  dead zone hides, so that s is continuous at that sample: no torque step, and while the
  reference moves the law is the paper's, s continuing from where the rest left it.

- the breakaway pull, once per rest: a joint that the move leaves stuck outside the band
  (the encoder unchanged for ``stuck_time``) must have its torque carried across the whole
  stiction band before it moves back (friction reverses), and the law's own ramp there,
  Mbar (KP e + K c(s)) / L, is slow for a small error with a linear c (TDE-IVF: about
  2.3 N m/s at 4 counts, seconds to cross the band). So the compensator's torque toward the
  target is raised to at least ``pull_rate`` x effort limit per second until the joint
  breaks loose; then the pull is spent until the rest ends: the slip that follows is the
  law's own, and a slip that lands outside the band again is not chased (a chase, measured,
  is a limit cycle: a breakaway slip travels 4-6 counts, the TDE's acceleration estimate
  being quantized). It adds at most ``pull_limit`` x effort limit in all. TDC, which has no
  compensator, is not touched.

``quiet = False`` gives the paper's law at rest too; the experiment harness sets it for the
paper's protocol, so that the reproduction is the paper's law.
"""

from __future__ import annotations

from dataclasses import dataclass

from tde_fuzzy_controller.core.checks import check_number, check_vector

import numpy as np

__all__ = ['AT2_DEADBAND', 'BreakawayPull', 'PAPER_REST', 'RestConfig']

#: 1.5 counts of the AT2's encoder (6.39e-6 rad): a measured error within it means a true
#: error of at most 2 counts.
AT2_DEADBAND = 9.6e-6


@dataclass(frozen=True)
class RestConfig:
    """
    Shaping of s while the reference is at rest (the module describes why and how).

    Attributes
    ----------
    quiet : bool
        Whether to shape s at rest at all (False: the paper's s everywhere).
    deadband : tuple of float
        Half-width of the dead zone on e, rad, per joint.
    fade_time : float
        Time constant, s, with which integral(e) and the anchors of s fade at rest: a few
        control periods, so that s has no step and c(s) of TDE-TSM, the steepest at s = 0,
        adds little torque while it fades.
    pull_rate : float
        Breakaway pull: the least rate, per second and as a fraction of the joint's effort
        limit, at which the compensator's torque toward the target rises while the joint
        is stuck outside the band (0: off). 0.5: a band of 20 % of the limit (the AT2's
        stiction band, 2 x 7.5 of 76 N m and 2 x 3.75 of 38 N m) is crossed in 0.4 s.
    pull_limit : float
        The most torque the pull adds in one rest, as a fraction of the effort limit.
    stuck_time : float
        How long, s, the measured position must stay unchanged outside the band before the
        joint counts as stuck (shorter: a joint still settling counts as stuck and is
        pushed past the target).

    """

    quiet: bool = True
    deadband: tuple[float, ...] = (AT2_DEADBAND, AT2_DEADBAND, AT2_DEADBAND)
    fade_time: float = 0.01
    pull_rate: float = 0.5
    pull_limit: float = 0.3
    stuck_time: float = 0.02

    def validate(self, n: int) -> None:
        """Raise ValueError naming the first invalid field, for ``n`` joints (if quiet)."""
        check_number('rest.fade_time', self.fade_time, strict=True, unit='s')
        check_number('rest.pull_rate', self.pull_rate, unit='1/s')
        check_number('rest.pull_limit', self.pull_limit)
        check_number('rest.stuck_time', self.stuck_time, unit='s')
        if self.quiet:
            check_vector('rest.deadband', self.deadband, n)


class BreakawayPull:
    """
    The breakaway pull of the quiet hold, per joint (the module describes why).

    :meth:`apply` raises the compensator's torque toward the target to at least
    ``rate * dt`` per step on a joint at rest, outside the band and unmoved for
    ``stuck_time`` since its rest began, until the joint moves after having been pulled,
    or ``cap`` N m have been added; then the pull is spent until the joint's rest ends.
    """

    def __init__(self, n: int):
        self._still = np.zeros(n)                  # s the position has been unchanged
        self._added = np.zeros(n)                  # N m the pull added in this rest
        self._pulled = np.zeros(n, dtype=bool)     # pulled in this rest
        self._spent = np.zeros(n, dtype=bool)      # broken loose after a pull, or capped
        self._active = np.zeros(n, dtype=bool)
        self._toward = np.zeros(n)
        self._sign = np.zeros(n)
        self._clear = True                         # no rest remembered (apply_values)

    @property
    def added(self) -> np.ndarray:
        """Return the torque the pull added in the current rest, N m, per joint (read only)."""
        return self._added

    def reset(self) -> None:
        """Forget every rest (at activation)."""
        self._still[:] = 0.0
        self._added[:] = 0.0
        self._pulled[:] = False
        self._spent[:] = False
        self._clear = True

    def apply(self, compensator: np.ndarray, at_rest: np.ndarray, e: np.ndarray,
              dq: np.ndarray, deadband: np.ndarray, dt: float, rate: np.ndarray,
              cap: np.ndarray, stuck_time: float) -> None:
        """Raise ``compensator`` (N m, in place) where the pull acts, after a step."""
        self._clear = False
        moved = dq != 0.0
        idle = ~at_rest
        self._still += dt
        self._still[moved | idle] = 0.0      # still since the rest began
        for flags in (self._pulled, self._spent):
            flags[idle] = False
        self._added[idle] = 0.0
        self._spent |= self._pulled & moved
        active = self._active
        np.greater(np.abs(e), deadband, out=active)
        active &= at_rest
        active &= ~self._spent
        active &= self._still >= stuck_time
        if active.any():
            self._lift(compensator, e, dt, rate, cap)

    def apply_values(self, compensator: list, at_rest: list, e: list, dq: list,
                     deadband: list, dt: float, rate: np.ndarray, cap: np.ndarray,
                     stuck_time: float) -> None:
        """
        Do :meth:`apply` on lists of floats (``compensator`` in place): the step on floats.

        The bookkeeping joint by joint, the same operations; the lift itself, rare, is the
        numpy one (np.sign, np.maximum), on arrays.
        """
        if not any(at_rest):   # every joint idle: its rest is forgotten (as reset does)
            if not self._clear:
                self.reset()
            return
        self._clear = False
        still = self._still.tolist()
        added = self._added.tolist()
        pulled = self._pulled.tolist()
        spent = self._spent.tolist()
        active = [False] * len(still)
        changed = False   # a flag or the added torque changed (else not written back)
        for i, (rest, moved) in enumerate(zip(at_rest, [v != 0.0 for v in dq])):
            if not rest:
                changed = changed or pulled[i] or spent[i] or added[i] != 0.0
                still[i] = added[i] = 0.0
                pulled[i] = spent[i] = False
                continue
            still[i] = 0.0 if moved else still[i] + dt
            if pulled[i] and moved and not spent[i]:
                spent[i] = changed = True
            active[i] = abs(e[i]) > deadband[i] and not spent[i] and still[i] >= stuck_time
        self._still[:] = still
        if changed:
            self._added[:] = added
            self._pulled[:] = pulled
            self._spent[:] = spent
        if any(active):
            self._active[:] = active
            compensator[:] = self.lift_values(compensator, e, dt, rate, cap)

    def lift_values(self, compensator: list, e: list, dt: float, rate: np.ndarray,
                    cap: np.ndarray) -> list:
        """Return ``compensator`` raised where ``_active`` (the lift, on new arrays)."""
        out = np.array(compensator)
        self._lift(out, np.array(e), dt, rate, cap)
        return out.tolist()

    def _lift(self, compensator: np.ndarray, e: np.ndarray, dt: float, rate: np.ndarray,
              cap: np.ndarray) -> None:
        """Raise ``compensator`` where ``self._active``; count the torque added."""
        active = self._active
        np.sign(e, out=self._sign)
        np.multiply(self._sign, compensator, out=self._toward)
        lift = np.minimum(np.maximum(rate * dt - self._toward, 0.0), cap - self._added)
        lift[~active] = 0.0
        np.maximum(lift, 0.0, out=lift)
        compensator += self._sign * lift
        self._added += lift
        self._pulled |= active
        self._spent |= active & (self._added >= cap)


#: The paper's s at rest too.
PAPER_REST = RestConfig(quiet=False)
