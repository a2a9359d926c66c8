"""
Validated, immutable configuration of the controller core.

A :class:`ControllerConfig` is built from parameters, validated once, and then handed to the
core in one assignment; the control step only reads it. ``validate()`` raises ValueError with
a message that names the parameter, so a node can pass the reason back to ``ros2 param set``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from tde_fuzzy_controller.core.checks import check_joints, check_vector
from tde_fuzzy_controller.fuzzy import FisConfig
from tde_fuzzy_controller.core.trajectory import ProfileConfig

__all__ = ['BASELINES', 'LAWS', 'ControllerConfig']

#: Control laws the core implements, by the name of the ``law`` parameter.
LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')

#: Baselines the node can run instead (not model-free; see :mod:`.baselines`).
BASELINES = ('pid', 'ctc')

PAPER_M_BAR = (0.789, 0.713, 0.357)


@dataclass(frozen=True)
class ControllerConfig:
    """
    Everything the model-free controller needs, per joint.

    Attributes
    ----------
    joints : tuple of str
        Joint names; the order of every per-joint array and of the published efforts.
    law : str
        One of :data:`LAWS`, or of :data:`BASELINES`.
    kp, kd : tuple of float
        Gains of the desired error dynamics e'' + KD e' + KP e = 0 (1/s^2, 1/s).
    m_bar : tuple of float
        Diagonal of the constant inertia estimate M-bar, kg m^2.
    effort_limits : tuple of float
        Symmetric torque limits, N m; every published effort is clipped to them.
    k : tuple of float
        Compensator gain K, 1/s (the compensator term is Mbar K c(s)); the paper's
        diag(10, 15, 20), used for TDE-IVF, TDE-TSM and TDE-Fuzzy alike.
    gamma : tuple of float
        Exponent of TDE-TSM's sig(s)^gamma, 0 < gamma <= 1 (paper: 0.4).
    fis : FisConfig
        The Mamdani FIS of TDE-Fuzzy (default: the paper's sets and rules).
    law_switch_time : float
        Seconds over which the compensator torque is cross-faded after the law or its
        compensator parameters change (0: at once).
    trajectory : ProfileConfig
        The built-in reference.

    """

    joints: tuple[str, ...] = ('waist', 'shoulder', 'elbow')
    law: str = 'tdc'
    kp: tuple[float, ...] = (100.0, 100.0, 100.0)
    kd: tuple[float, ...] = (20.0, 20.0, 20.0)
    m_bar: tuple[float, ...] = PAPER_M_BAR
    effort_limits: tuple[float, ...] = (76.0, 76.0, 38.0)
    k: tuple[float, ...] = (10.0, 15.0, 20.0)
    gamma: tuple[float, ...] = (0.4, 0.4, 0.4)
    fis: FisConfig = field(default_factory=FisConfig.paper)
    law_switch_time: float = 0.05
    trajectory: ProfileConfig = field(default_factory=ProfileConfig)

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return len(self.joints)

    def validate(self) -> None:
        """Raise ValueError naming the first invalid parameter."""
        n = check_joints(self.joints)
        if self.law not in LAWS + BASELINES:
            raise ValueError(f'law: unknown law {self.law!r}; choose one of '
                             f'{", ".join(LAWS + BASELINES)}')
        check_vector('kp', self.kp, n)
        check_vector('kd', self.kd, n)
        check_vector('m_bar', self.m_bar, n, strict=True)
        check_vector('effort_limits', self.effort_limits, n, strict=True)
        check_vector('k', self.k, n)
        check_vector('gamma', self.gamma, n, strict=True, maximum=1.0)
        if not (math.isfinite(self.law_switch_time) and self.law_switch_time >= 0.0):
            raise ValueError(f'law_switch_time = {self.law_switch_time}: must be >= 0 s')
        self.fis.validate()
        self.trajectory.validate()
