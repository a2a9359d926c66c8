"""
Mamdani fuzzy compensator ``fuzzy(s)`` of the TDE-Fuzzy law, eq. (16)-(17), ROS-free.

Section 2.2 of the paper: one input (a joint's integral sliding variable s), one output, and
rules "if s is A then the output is B". Singleton fuzzifier, min implication, max
aggregation, centroid defuzzifier::

    x      = clip(s / input_scale, input_range)            the FIS input
    w_r    = mu_A_r(x)                                      firing strength of rule r
    M(y)   = max_r min(w_r, mu_B_r(y)),  y in output_range  aggregated output set
    'centroid'      fuzzy = int y M(y) dy / int M(y) dy     exact, continuous universe
    'centroid_101'  fuzzy = sum y_k M(y_k) / sum M(y_k)     MATLAB evalfis: 101 points y_k

**No rule fires** (every w_r = 0), or the aggregated set has zero area (zero sum for
'centroid_101'): the output is 0.0 -- no exception, no NaN. NaN in gives NaN out; +-inf
is clipped like any other out-of-range input.

The fast path (:meth:`MamdaniFis.evaluate`, :meth:`MamdaniFis.evaluate_into`) is exact up
to rounding: it evaluates the piecewise-rational table of :mod:`.table`, fitted from and
checked against the slow references of :mod:`.reference`.
"""

from __future__ import annotations

from bisect import bisect_right
import time
from typing import Callable, NamedTuple, Union

import numpy as np

from tde_fuzzy_controller.fuzzy.config import check_structure, FisConfig
from tde_fuzzy_controller.fuzzy.membership import scalar_or_array
from tde_fuzzy_controller.fuzzy.reference import ratio
from tde_fuzzy_controller.fuzzy.table import build

__all__ = ['MamdaniFis']

_VECTOR_MIN = 32            # evaluate_into switches to numpy above this many values


class _Hot(NamedTuple):
    """What the scalar evaluator reads per call, as plain Python values (no attributes)."""

    odd: bool                       # tabulated for x >= 0 and mirrored
    lo: float                       # the tabulated domain [lo, hi] of x
    hi: float
    scale: float                    # input_scale: x = s / scale
    breaks: list                    # the table's breakpoints, ascending
    rows: list                      # per segment (x0, 1/width, N, D in Horner order)
    values: list                    # fuzzy at each breakpoint
    v_lo: float                     # fuzzy(lo), fuzzy(hi): what a clipped input gives
    v_hi: float


def _scalar_evaluator(hot: _Hot) -> Callable[[float], float]:
    """Return the one scalar evaluator: fuzzy(x) for one raw input x (a Python float)."""
    # The fields become the closure's cells, read without an unpacking or attribute
    # lookup per call (measured: that cost ~0.07 us per value on the control path).
    odd, lo, hi, scale, breaks, rows, values, v_lo, v_hi = hot

    def fuzzy(x: float) -> float:
        x /= scale
        sign = 1.0
        if odd and x < 0.0:
            x, sign = -x, -1.0
        if x <= lo:
            return sign * v_lo
        if x >= hi:
            return sign * v_hi
        k = bisect_right(breaks, x) - 1
        if x == breaks[k]:
            return sign * values[k]
        x0, iw, n3, n2, n1, n0, d3, d2, d1, d0 = rows[k]
        t = (x - x0) * iw
        return sign * ((((n3 * t + n2) * t + n1) * t + n0)
                       / (((d3 * t + d2) * t + d1) * t + d0))
    return fuzzy


class MamdaniFis:
    """
    The FIS of a :class:`FisConfig`, built once, then evaluated on the control path.

    Building validates the config (:class:`~.errors.FisError` with the reason) and tabulates the
    configured defuzzifier exactly (see :mod:`.table`); this takes a few tens of
    ms, once per distinct config (cached). :meth:`evaluate` and :meth:`evaluate_into`
    allocate no arrays and raise nothing. :meth:`exact_centroid` and
    :meth:`discrete_centroid_101` are the slow references, computed from the definition,
    independent of the table and of ``defuzzifier``.

    Attributes
    ----------
    config : FisConfig
        The validated configuration.
    build_seconds : float
        Wall time of the construction, s.
    fit_error : float
        Worst |table - reference| seen at the check points while building.

    """

    def __init__(self, config: FisConfig):
        start = time.perf_counter()
        check_structure(config)
        self.config = config
        self._geometry, self._table = build(config)
        self.fit_error = self._table.fit_error
        t = self._table
        self._hot = _Hot(t.odd, t.lo, t.hi, self._geometry.scale, t.break_list, t.rows,
                         t.value_list, t.value_list[0], t.value_list[-1])
        self._fuzzy = _scalar_evaluator(self._hot)
        self.build_seconds = time.perf_counter() - start

    @property
    def breakpoints(self) -> np.ndarray:
        """Return the table's segment boundaries in x = s / input_scale (a copy)."""
        return self._table.breaks.copy()

    @property
    def n_segments(self) -> int:
        """Return the number of segments of the table."""
        return self._table.n_segments

    def evaluate(self, x: float) -> float:
        """
        Return fuzzy(x) for one raw input x = s (divided by input_scale, then clipped).

        About 0.4 us. 0.0 where no rule fires; NaN for NaN.
        """
        return self._fuzzy(float(x))

    def evaluate_into(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """
        Write fuzzy(s_i) into ``out[i]`` for a vector of joints; return ``out``.

        Parameters
        ----------
        s : numpy.ndarray
            Raw inputs, one per joint, 1-D.
        out : numpy.ndarray
            Float array of the same length, overwritten.

        Returns
        -------
        numpy.ndarray
            ``out``. A loop over Python floats for up to 32 values (no arrays allocated,
            about 1.5 us for 3 joints), numpy above that.

        """
        if len(s) > _VECTOR_MIN:
            out[...] = self._table.eval_array(np.asarray(s, dtype=float) /
                                              self._geometry.scale)
            return out
        fuzzy = self._fuzzy
        i = 0
        for x in s.tolist():
            out[i] = fuzzy(x)
            i += 1
        return out

    def evaluate_list(self, s: list) -> list:
        """Return fuzzy(s_i) for a list of raw inputs (Python floats), as a list."""
        return list(map(self._fuzzy, s))

    def evaluate_array(self, x) -> np.ndarray:
        """Return fuzzy(x) for raw inputs of any shape (vectorised, allocates)."""
        return self._table.eval_array(np.asarray(x, dtype=float) / self._geometry.scale)

    def firing_strengths(self, x) -> np.ndarray:
        """Return the rules' firing strengths at raw input(s) x, shape (..., rules)."""
        shape = np.shape(x)
        w = self._geometry.firing(self._geometry.normalize(x))
        return w.reshape(shape + (w.shape[1],))

    def exact_centroid(self, x) -> Union[float, np.ndarray]:
        """
        Return the exact centroid at raw input(s) x from the definition (slow reference).

        M(y) = max_r min(w_r, mu_r(y)) is integrated in closed form between all its
        kinks (vertices, clip-level intersections, pairwise edge intersections, the
        universe's ends). 0.0 where the area is zero.
        """
        g = self._geometry
        return scalar_or_array(ratio(*g.exact_nd(g.normalize(x))).reshape(np.shape(x)), x)

    def discrete_centroid_101(self, x) -> Union[float, np.ndarray]:
        """
        Return MATLAB's discrete centroid at raw input(s) x (slow reference).

        sum_k y_k M(y_k) / sum_k M(y_k) on the 101 points y_k = linspace(output_range);
        0.0 where the sum is zero.
        """
        g = self._geometry
        return scalar_or_array(ratio(*g.discrete_nd(g.normalize(x))).reshape(np.shape(x)), x)
