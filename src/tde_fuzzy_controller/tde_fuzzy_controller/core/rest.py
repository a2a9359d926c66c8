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

``quiet = False`` gives the paper's law at rest too; the experiment harness sets it for the
paper's protocol, so that the reproduction is the paper's law.
"""

from __future__ import annotations

from dataclasses import dataclass

from tde_fuzzy_controller.core.checks import check_number, check_vector

__all__ = ['AT2_DEADBAND', 'PAPER_REST', 'RestConfig']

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

    """

    quiet: bool = True
    deadband: tuple[float, ...] = (AT2_DEADBAND, AT2_DEADBAND, AT2_DEADBAND)
    fade_time: float = 0.01

    def validate(self, n: int) -> None:
        """Raise ValueError naming the first invalid field, for ``n`` joints (if quiet)."""
        check_number('rest.fade_time', self.fade_time, strict=True, unit='s')
        if self.quiet:
            check_vector('rest.deadband', self.deadband, n)


#: The paper's s at rest too.
PAPER_REST = RestConfig(quiet=False)
