"""
Reference trajectories: quintic point-to-point segments and the paper's test profile.

The paper (section 3) moves every joint from its initial position to a first target and back
in 0-10 s, then to a second target and back in 10-20 s, each move a fifth-order polynomial
with zero velocity and acceleration at both ends. :class:`QuinticProfile` is that profile for
any list of targets; it is sampled into caller-owned arrays so that the control step allocates
nothing, either at a time since its start in seconds (:meth:`QuinticProfile.sample`) or at
a joint-state stamp in integer nanoseconds (:meth:`QuinticProfile.sample_ns`, the
controller's way: the time since activation is then a difference of integers, whatever
the epoch of the stamps).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.stamps import NS

__all__ = ['ProfileConfig', 'QuinticProfile', 'quintic']


def quintic(tau: float) -> tuple[float, float, float]:
    """
    Return the normalised quintic blend and its first two derivatives at ``tau``.

    The blend p(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 goes from 0 to 1 on [0, 1] with zero
    first and second derivatives at both ends; ``tau`` is clipped to [0, 1].

    Returns
    -------
    (p, dp/dtau, d2p/dtau2)

    """
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    t3 = t2 * tau
    p = t3 * (10.0 - 15.0 * tau + 6.0 * t2)
    dp = 30.0 * t2 * (1.0 - 2.0 * tau + t2)
    ddp = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)
    return p, dp, ddp


@dataclass(frozen=True)
class ProfileConfig:
    """
    Settings of the built-in reference.

    Attributes
    ----------
    targets_deg : sequence of float
        Displacements, deg, that every joint visits in turn, each out and back to the start:
        the paper's protocol is (30, 45).
    move_duration : float
        Duration, s, of each single move (out, or back); the paper's is 5 s, so each target
        takes 10 s.

    """

    targets_deg: tuple[float, ...] = (30.0, 45.0)
    move_duration: float = 5.0

    def validate(self) -> None:
        """Raise ValueError naming the first invalid field."""
        if len(self.targets_deg) == 0:
            raise ValueError('trajectory.targets_deg: needs at least one target')
        if not all(math.isfinite(x) for x in self.targets_deg):
            raise ValueError('trajectory.targets_deg: every target must be finite')
        if not (math.isfinite(self.move_duration) and self.move_duration > 0.0):
            raise ValueError('trajectory.move_duration: must be a finite number > 0 s')

    @property
    def duration(self) -> float:
        """Return the total duration of the profile, s."""
        return 2.0 * self.move_duration * len(self.targets_deg)


class QuinticProfile:
    """
    The paper's protocol: each joint goes start -> start + target -> start per target.

    The start is the joint position measured when the controller activates, so the reference
    begins exactly where the arm is (no step at activation); with the arm at 0 deg this is the
    paper's absolute 0 -> 30 -> 0 -> 45 -> 0 deg profile. After the last move the reference
    holds the start. ``start_ns`` is the stamp of that activation, integer ns, the origin of
    :meth:`sample_ns`.
    """

    def __init__(self, config: ProfileConfig, start: Sequence[float], start_ns: int = 0):
        config.validate()
        self.start_ns = int(start_ns)
        self._start = np.array(start, dtype=float)
        self._start_values = self._start.tolist()
        self._targets = [math.radians(x) for x in config.targets_deg]
        self._move = float(config.move_duration)
        self.duration = config.duration

    def sample(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """Write position (rad), velocity (rad/s), acceleration (rad/s^2) ``t`` s after start."""
        k = int(t // self._move) if t > 0.0 else 0
        if t <= 0.0 or k >= 2 * len(self._targets):
            q[:] = self._start
            qd.fill(0.0)   # fill: a tenth of the cost of qd[:] = 0.0 (measured)
            qdd.fill(0.0)
            return
        amplitude = self._targets[k // 2]
        p, dp, ddp = quintic((t - k * self._move) / self._move)
        if k % 2 == 1:  # on the way back
            p, dp, ddp = 1.0 - p, -dp, -ddp
        scale_v = amplitude / self._move
        shift = amplitude * p   # start + shift on floats: numpy's sum, without a temporary
        q[:] = [x + shift for x in self._start_values]
        qd.fill(scale_v * dp)
        qdd.fill(scale_v / self._move * ddp)

    def sample_ns(self, t_ns: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """Write the reference at the stamp ``t_ns`` (absolute, integer ns), as :meth:`sample`."""
        # Subtract as integers, convert the difference once: independent of the epoch
        # (seconds(), inlined on the control path).
        self.sample((t_ns - self.start_ns) / NS, q, qd, qdd)
