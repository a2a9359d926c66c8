"""
The fast exact form of fuzzy(x): a piecewise-rational table, built once per config.

The table behind the fast path (:meth:`~.mamdani.MamdaniFis.evaluate`,
:meth:`~.mamdani.MamdaniFis.evaluate_into`) is exact up to rounding. M is piecewise linear
in y and, between consecutive *kinks* in x, its breakpoints move linearly with the firing
strengths, which are linear in x. So the two integrals are polynomials in x there
(numerator cubic, denominator quadratic; both linear for the 101-point sum) and fuzzy(x) =
N(x) / D(x) is stored per segment as two cubics in the local coordinate t in [0, 1]. The
kinks are the input sets' vertices, the x where two firing strengths are equal, and the x
where a firing strength equals a level at which the aggregated set changes shape (1, and
the heights where output edges cross each other, the universe's ends or a vertical output
edge; for 'centroid_101' every sampled membership value). The cubics are fitted at build
time from the slow reference (:mod:`.reference`) and checked at seven more points; a
segment that fails is tried with the common factor t or 1 - t removed (where N and D both
vanish at an end, next to an input gap) and otherwise halved. Every kink also keeps the
reference value itself, used when the input hits it exactly (vertical input edges, the ends
of a gap). A mirror-symmetric FIS (the paper's) is tabulated for x >= 0 and mirrored, so
that fuzzy(-x) = -fuzzy(x) and fuzzy(0) = 0 hold exactly, not just to rounding.
"""

from __future__ import annotations

import collections
import math
import threading
from typing import TYPE_CHECKING

import numpy as np

from tde_fuzzy_controller.fuzzy.errors import FisError
from tde_fuzzy_controller.fuzzy.reference import Geometry, ratio

if TYPE_CHECKING:                        # annotations only: config imports us
    from tde_fuzzy_controller.fuzzy.config import FisConfig

__all__ = ['Table', 'build', 'check_sign']

_SIGN_GRID = 20001          # points of the grid the stability condition is checked on
_FIT_TOL = 1e-12            # accepted |fit - reference| at the check points of a segment
_MAX_SPLITS = 60            # halvings of a segment before its best fit is accepted

# Fit nodes (Chebyshev points of the first kind on [0, 1], strictly inside so that a jump
# at a segment's end is not sampled) and the check points of each segment.
_T_NODES = 0.5 - 0.5 * np.cos((2.0 * np.arange(4) + 1.0) * np.pi / 8.0)
_VINV = np.linalg.inv(np.vander(_T_NODES, 4, increasing=True))
_T_CHECK = np.array([1e-7, 0.01, 0.17, 0.5, 0.83, 0.99, 1.0 - 1e-7])
# Common factors of N and D tried per segment: none, a zero at t = 0, at t = 1, at both.
_FACTORS = (
    lambda t: np.ones_like(t),
    lambda t: t,
    lambda t: 1.0 - t,
    lambda t: t * (1.0 - t),
)


def _horner(coeffs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate cubics with ascending coefficients (m, 4) at t (k,): shape (m, k)."""
    p = coeffs[:, 3:4] * t
    for i in (2, 1):
        p = (p + coeffs[:, i:i + 1]) * t
    return p + coeffs[:, 0:1]


def _min_on_unit(coeffs: np.ndarray) -> np.ndarray:
    """Return the minimum over t in [0, 1] of cubics with ascending coefficients (m, 4)."""
    a, b, c = 3.0 * coeffs[:, 3], 2.0 * coeffs[:, 2], coeffs[:, 1]
    with np.errstate(all='ignore'):
        disc = b * b - 4.0 * a * c
        q = -0.5 * (b + np.copysign(np.sqrt(disc), b))
        roots = np.stack([q / a, c / q, -c / b, np.zeros_like(a), np.ones_like(a)], axis=1)
    roots[~np.isfinite(roots) | (roots < 0.0) | (roots > 1.0)] = 0.0
    values = coeffs[:, 0:1] + roots * (coeffs[:, 1:2] + roots * (
        coeffs[:, 2:3] + roots * coeffs[:, 3:4]))
    return values.min(axis=1)


def _fit(ref, x0: np.ndarray, width: np.ndarray):
    """
    Fit N and D of each segment [x0, x0 + width] from the reference; verify.

    Returns ascending coefficients of N and D (m, 4), whether each segment verified, and
    its worst |fit - reference| at the check points.
    """
    m = x0.size
    xn = x0[:, None] + width[:, None] * _T_NODES
    xc = x0[:, None] + width[:, None] * _T_CHECK
    num_n, den_n = (v.reshape(m, -1) for v in ref(xn))
    num_c, den_c = (v.reshape(m, -1) for v in ref(xc))
    ref_c = ratio(num_c, den_c)
    c_num = np.zeros((m, 4))
    c_den = np.zeros((m, 4))
    err = np.full(m, np.inf)
    ok = np.zeros(m, dtype=bool)
    for factor in _FACTORS:
        f_n = factor(_T_NODES)
        a_num = (num_n / f_n) @ _VINV.T
        a_den = (den_n / f_n) @ _VINV.T
        with np.errstate(all='ignore'):
            e = np.max(np.abs(_horner(a_num, _T_CHECK) / _horner(a_den, _T_CHECK) - ref_c),
                       axis=1)
        scale = np.max(np.abs(a_den), axis=1)
        e[~(_min_on_unit(a_den) > 1e-12 * scale)] = np.inf     # D must stay > 0
        e[~np.isfinite(e)] = np.inf
        better = ~ok & (e < err)
        c_num[better], c_den[better], err[better] = a_num[better], a_den[better], e[better]
        ok |= e <= _FIT_TOL
    gap = np.all(den_n == 0.0, axis=1) & np.all(den_c == 0.0, axis=1)
    c_num[gap] = 0.0
    c_den[gap] = (1.0, 0.0, 0.0, 0.0)                       # fuzzy = 0 / 1 in a gap
    err[gap] = 0.0
    ok |= gap
    return c_num, c_den, ok, err


class Table:
    """fuzzy(x) for the normalised input x: per segment, two cubics; per kink, a value."""

    def __init__(self, geometry: Geometry, defuzzifier: str):
        # Attributes: odd, lo, hi (the tabulated domain), x0, inv_width, c_num, c_den
        # (per segment), breaks, point_values (per kink), fit_error, splits; and plain
        # Python copies (rows, break_list, value_list) for the scalar evaluator.
        self.odd = geometry.odd
        self.lo = 0.0 if self.odd else geometry.lo      # odd: tabulate x >= 0 only
        self.hi = geometry.hi
        ref = geometry.exact_nd if defuzzifier == 'centroid' else geometry.discrete_nd
        levels = (geometry.levels_exact if defuzzifier == 'centroid'
                  else geometry.levels_101)
        xs = geometry.x_candidates(levels)
        xs = np.unique(np.concatenate([[self.lo], xs[xs >= self.lo]]))
        min_width = 1e-13 * (self.hi - self.lo)
        xs = xs[np.concatenate([[True], np.diff(xs) > min_width])]
        xs[-1] = self.hi
        x0, x1 = xs[:-1], xs[1:]
        parts = []
        self.fit_error = 0.0
        self.splits = 0
        for depth in range(_MAX_SPLITS + 1):
            width = x1 - x0
            c_num, c_den, ok, err = _fit(ref, x0, width)
            accept = ok | (width <= 8.0 * min_width) | (depth == _MAX_SPLITS)
            parts.append((x0[accept], width[accept], c_num[accept], c_den[accept]))
            if accept.any():
                self.fit_error = max(self.fit_error, float(err[accept].max()))
            x0, x1 = x0[~accept], x1[~accept]
            if x0.size == 0:
                break
            self.splits += x0.size
            mid = 0.5 * (x0 + x1)
            x0, x1 = np.concatenate([x0, mid]), np.concatenate([mid, x1])
        x0 = np.concatenate([p[0] for p in parts])
        order = np.argsort(x0)
        self.x0 = x0[order]
        self.inv_width = 1.0 / np.concatenate([p[1] for p in parts])[order]
        self.c_num = np.concatenate([p[2] for p in parts])[order]
        self.c_den = np.concatenate([p[3] for p in parts])[order]
        self.breaks = np.concatenate([self.x0, [self.hi]])
        self.point_values = ratio(*ref(self.breaks))
        if self.odd:
            # fuzzy(0) = 0 exactly and N(0) = 0 in the first segment, so that the sign
            # of fuzzy(x) is right for the tiniest x too (the fit leaves ~1e-18 there).
            self.point_values[0] = 0.0
            if self.c_den[0, 0] > 0.0 and abs(self.c_num[0, 0]) < 1e-12:
                self.c_num[0, 0] = 0.0
        # Python-side copies for the scalar loop: one tuple per segment, coefficients in
        # Horner order, plus a NaN segment that a NaN input lands in.
        rows = np.column_stack([self.x0, self.inv_width, self.c_num[:, ::-1],
                                self.c_den[:, ::-1]])
        self.rows = [tuple(r) for r in rows.tolist()] + [(math.nan,) * 10]
        self.break_list = self.breaks.tolist()
        self.value_list = self.point_values.tolist()

    @property
    def n_segments(self) -> int:
        return self.x0.size

    def eval_array(self, x: np.ndarray) -> np.ndarray:
        """Return fuzzy at normalised inputs ``x`` (any shape), vectorised."""
        x = np.asarray(x, dtype=float)
        if self.odd:
            negative = x < 0.0
            y = self._eval_domain(np.where(negative, -x, x))
            y = np.where(negative, -y.reshape(x.shape), y.reshape(x.shape))
        else:
            y = self._eval_domain(x).reshape(x.shape)
        return y

    def _eval_domain(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.atleast_1d(x), self.lo, self.hi)
        k = np.searchsorted(self.breaks, x, side='right') - 1       # NaN -> last break
        seg = np.minimum(k, self.x0.size - 1)
        t = (x - self.x0[seg]) * self.inv_width[seg]
        cn, cd = self.c_num[seg], self.c_den[seg]
        num = ((cn[..., 3] * t + cn[..., 2]) * t + cn[..., 1]) * t + cn[..., 0]
        den = ((cd[..., 3] * t + cd[..., 2]) * t + cd[..., 1]) * t + cd[..., 0]
        y = num / den
        hit = x == self.breaks[k]
        y[hit] = self.point_values[k[hit]]
        return y


def _build(config: FisConfig) -> tuple[Geometry, Table]:
    geometry = Geometry(config)
    table = Table(geometry, config.defuzzifier)
    if not config.allow_unstable:
        check_sign(geometry, table)
    return geometry, table


class _BuildCache:
    """
    :func:`build`: the geometry and the table of a config, cached by value.

    Like ``functools.lru_cache(maxsize=16)`` (``cache_info()``, ``cache_clear()``), and
    :meth:`remember` takes a result built elsewhere (the controller node's build process,
    :mod:`.build_process`), so that the next ``build`` of that config is a hit.
    """

    CacheInfo = collections.namedtuple('CacheInfo', 'hits misses maxsize currsize')

    def __init__(self, maxsize: int):
        self._maxsize = maxsize
        self._entries: collections.OrderedDict = collections.OrderedDict()
        self._lock = threading.Lock()
        self._hits = self._misses = 0

    def __call__(self, config: FisConfig) -> tuple[Geometry, Table]:
        """
        Build the geometry and the table of a structurally valid config; check the sign.

        Cached by value (configs are frozen and hashable; tables are never modified), so
        that ``validate()`` followed by ``MamdaniFis(config)`` builds once. Failures are not
        cached.
        """
        with self._lock:
            built = self._entries.get(config)
            if built is not None:
                self._entries.move_to_end(config)
                self._hits += 1
                return built
            self._misses += 1
        built = _build(config)
        self.remember(config, built)
        return built

    def cached(self, config: FisConfig) -> bool:
        """Return whether ``config`` has an entry (not counted as a hit or a miss)."""
        with self._lock:
            return config in self._entries

    def remember(self, config: FisConfig, built: tuple[Geometry, Table]) -> None:
        """Keep ``built`` (what :func:`build` returns for ``config``) as its entry."""
        with self._lock:
            self._entries[config] = built
            self._entries.move_to_end(config)
            while len(self._entries) > self._maxsize:
                self._entries.popitem(last=False)

    def cache_info(self) -> 'CacheInfo':
        """Return hits, misses, maxsize and the current size, as lru_cache does."""
        with self._lock:
            return self.CacheInfo(self._hits, self._misses, self._maxsize, len(self._entries))

    def cache_clear(self) -> None:
        """Forget every entry and reset the counts."""
        with self._lock:
            self._entries.clear()
            self._hits = self._misses = 0


build = _BuildCache(maxsize=16)


def check_sign(geometry: Geometry, table: Table) -> None:
    """
    Raise :class:`~.errors.FisError` at the first x != 0 where x * fuzzy(x) > 0 fails.

    Checked on a grid of 20001 points of the input universe plus every breakpoint of the
    table. The error's path is () (the FIS as a whole).
    """
    lo, hi = geometry.lo, geometry.hi
    grid = lo + (hi - lo) * (np.arange(_SIGN_GRID) / (_SIGN_GRID - 1.0))
    grid[np.abs(grid) < 1e-12 * (hi - lo)] = 0.0              # the grid's own zero
    xs = np.unique(np.concatenate([grid, table.breaks]))
    xs = xs[xs != 0.0]
    f = table.eval_array(xs)
    bad = ~(xs * f > 0.0)
    if bad.any():
        i = int(np.argmax(bad))
        raise FisError(
            (), f'stability condition x * fuzzy(x) > 0 fails at x = {xs[i]:.9g} '
            f'(x = s / input_scale), where fuzzy(x) = {f[i]:.9g}; '
            'change the sets or set allow_unstable')
