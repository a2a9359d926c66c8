"""
Compensators c(s) of the TDE laws: the only part in which the paper's four laws differ.

Each compensator maps the integral sliding variable s (one value per joint) to c(s); the law
adds Mbar K c(s) to the torque:

========== ================ ==========================================
law        c(s)             paper
========== ================ ==========================================
tdc        0                Hsia's TDC, eq. (9)
tde_ivf    s                ideal velocity feedback, eq. (22)
tde_tsm    |s|^gamma sgn s  terminal sliding mode, eq. (23), 0 < gamma < 1
tde_fuzzy  fuzzy(s)         the Mamdani FIS of section 2.2, eq. (17)
========== ================ ==========================================

Compensators are built once from a validated configuration (the FIS tables here) and then
evaluated into caller-owned arrays, without allocation.
"""

from __future__ import annotations

import abc

import numpy as np

from tde_fuzzy_controller.fuzzy import MamdaniFis

__all__ = ['Compensator', 'NoCompensator', 'LinearCompensator', 'PowerCompensator',
           'FuzzyCompensator', 'make_compensator']


class Compensator(abc.ABC):
    """Interface: ``evaluate(s, out)`` writes c(s) into ``out`` and returns it."""

    law = ''

    @abc.abstractmethod
    def evaluate(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write c(s) into ``out``; return ``out``."""

    def evaluate_list(self, s: np.ndarray, out: np.ndarray) -> list:
        """Return c(s) as Python floats, the values :meth:`evaluate` writes (``out``: scratch)."""
        return self.evaluate(s, out).tolist()


class NoCompensator(Compensator):
    """c(s) = 0: plain time-delay control."""

    law = 'tdc'

    def evaluate(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write zeros."""
        out.fill(0.0)
        return out

    def evaluate_list(self, s: np.ndarray, out: np.ndarray) -> list:
        """Return zeros."""
        return [0.0] * len(s)


class LinearCompensator(Compensator):
    """c(s) = s: TDE with ideal velocity feedback (TDE-IVF)."""

    law = 'tde_ivf'

    def evaluate(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Copy s."""
        out[:] = s
        return out

    def evaluate_list(self, s: np.ndarray, out: np.ndarray) -> list:
        """Return s."""
        return s.tolist()


class PowerCompensator(Compensator):
    """c(s) = sig(s)^gamma = |s|^gamma sgn(s): TDE with terminal sliding mode (TDE-TSM)."""

    law = 'tde_tsm'

    def __init__(self, gamma):
        self._gamma = np.array(gamma, dtype=float)
        self._tmp = np.zeros_like(self._gamma)

    def evaluate(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write |s|^gamma sgn(s)."""
        np.abs(s, out=self._tmp)
        np.power(self._tmp, self._gamma, out=self._tmp)
        np.sign(s, out=out)
        out *= self._tmp
        return out

    def evaluate_list(self, s: np.ndarray, out: np.ndarray) -> list:
        """
        Return |s|^gamma sgn(s): np.power as :meth:`evaluate` calls it, abs and sign on floats.

        abs() and np.abs both clear the sign bit; the sign below is np.sign's definition
        (+0.0 for either zero, NaN kept), so the values are :meth:`evaluate`'s to the bit.
        """
        values = s.tolist()
        power = self._tmp
        power[:] = [abs(x) for x in values]
        np.power(power, self._gamma, out=power)
        return [(1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0 if x == 0.0 else x) * p
                for x, p in zip(values, power.tolist())]


class FuzzyCompensator(Compensator):
    """c(s) = fuzzy(s), the Mamdani FIS (TDE-Fuzzy)."""

    law = 'tde_fuzzy'

    def __init__(self, fis: MamdaniFis):
        self.fis = fis

    def evaluate(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write fuzzy(s) per joint."""
        return self.fis.evaluate_into(s, out)

    def evaluate_list(self, s: np.ndarray, out: np.ndarray) -> list:
        """Return fuzzy(s) per joint."""
        return self.fis.evaluate_list(s.tolist())


def make_compensator(law: str, gamma=None, fis: MamdaniFis | None = None) -> Compensator:
    """
    Return the compensator of ``law`` (``fis``: the built FIS, for ``tde_fuzzy``).

    Raises ValueError for an unknown law.
    """
    if law == 'tdc':
        return NoCompensator()
    if law == 'tde_ivf':
        return LinearCompensator()
    if law == 'tde_tsm':
        return PowerCompensator(gamma)
    if law == 'tde_fuzzy':
        return FuzzyCompensator(fis)
    raise ValueError(f'law: unknown law {law!r}')
