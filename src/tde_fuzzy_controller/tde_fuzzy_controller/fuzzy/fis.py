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

The fast path (:meth:`MamdaniFis.evaluate`, :meth:`MamdaniFis.evaluate_into`) is exact
up to rounding. M is piecewise linear in y and, between consecutive *kinks* in x, its
breakpoints move linearly with the firing strengths, which are linear in x. So the two
integrals are polynomials in x there (numerator cubic, denominator quadratic; both linear
for the 101-point sum) and fuzzy(x) = N(x) / D(x) is stored per segment as two cubics in
the local coordinate t in [0, 1]. The kinks are the input sets' vertices, the x where two
firing strengths are equal, and the x where a firing strength equals a level at which the
aggregated set changes shape (1, and the heights where output edges cross each other, the
universe's ends or a vertical output edge; for 'centroid_101' every sampled membership
value). The cubics are fitted at build time from the slow reference
(:meth:`MamdaniFis.exact_centroid`, :meth:`MamdaniFis.discrete_centroid_101`) and checked
at seven more points; a segment that fails is tried with the common factor t or 1 - t
removed (where N and D both vanish at an end, next to an input gap) and otherwise halved.
Every kink also keeps the reference value itself, used when the input hits it exactly
(vertical input edges, the ends of a gap). A mirror-symmetric FIS (the paper's) is
tabulated for x >= 0 and mirrored, so that fuzzy(-x) = -fuzzy(x) and fuzzy(0) = 0 hold
exactly, not just to rounding.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, replace
import functools
import math
import numbers
import re
import time
from typing import Sequence, Union

import numpy as np

__all__ = ['DEFUZZIFIERS', 'PAPER_INPUT_SETS', 'PAPER_OUTPUT_SETS', 'PAPER_RULES',
           'FisConfig', 'MamdaniFis', 'membership', 'trapezoid', 'triangle']

#: Defuzzifiers by the name of ``FisConfig.defuzzifier``: the exact centroid over the
#: continuous output universe, and MATLAB evalfis' discrete centroid on 101 points.
DEFUZZIFIERS = ('centroid', 'centroid_101')

#: Number of output samples of the 'centroid_101' defuzzifier (MATLAB's default).
N_SAMPLES_101 = 101

#: Input sets of Fig. 2: (name, points); 3 points = triangle, 4 = trapezoid.
PAPER_INPUT_SETS = (
    ('NB', (-1.5, -1.0, -0.6, -0.3)),
    ('NM', (-0.65, -0.23, -0.11)),
    ('NS', (-0.285, -0.1, 0.0)),
    ('Zero', (-0.1, 0.0, 0.1)),
    ('PS', (0.0, 0.1, 0.285)),
    ('PM', (0.11, 0.23, 0.65)),
    ('PB', (0.3, 0.6, 1.0, 1.5)),
)

#: Output sets of Fig. 3.
PAPER_OUTPUT_SETS = (
    ('NB', (-1.5, -1.0, -0.9, -0.6)),
    ('NM', (-0.8, -0.6, -0.3)),
    ('NS', (-0.6, -0.3, -0.05)),
    ('Zero', (-0.1, 0.0, 0.1)),
    ('PS', (0.05, 0.3, 0.6)),
    ('PM', (0.3, 0.6, 0.8)),
    ('PB', (0.6, 0.9, 1.0, 1.5)),
)

#: Rules 1-7 of section 2.2 in the paper's order: (input set, output set).
PAPER_RULES = (
    ('Zero', 'Zero'), ('NB', 'NB'), ('NM', 'NM'), ('NS', 'NS'),
    ('PB', 'PB'), ('PM', 'PM'), ('PS', 'PS'),
)

_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*\Z')
_SIGN_GRID = 20001          # points of the grid the stability condition is checked on
_FIT_TOL = 1e-12            # accepted |fit - reference| at the check points of a segment
_MAX_SPLITS = 60            # halvings of a segment before its best fit is accepted
_VECTOR_MIN = 32            # evaluate_into switches to numpy above this many values
_CHUNK = 2048               # inputs per block of the vectorised exact reference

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


# --------------------------------------------------------------------------------------
# Membership functions
# --------------------------------------------------------------------------------------

def _corners(points: Sequence[float]) -> tuple[float, float, float, float]:
    """Return (a, b, c, d) of a set; a triangle (a, b, c) is the trapezoid (a, b, b, c)."""
    if len(points) == 3:
        a, b, c = points
        return float(a), float(b), float(b), float(c)
    a, b, c, d = points
    return float(a), float(b), float(c), float(d)


def _membership(x, a: float, b: float, c: float, d: float) -> np.ndarray:
    """
    Evaluate the trapezoid f(x; a, b, c, d) of the paper on an array (b == c: triangle).

    min((x - a)/(b - a), 1, (d - x)/(d - c)) clipped at 0 is the paper's piecewise
    definition term by term. A vertical edge (a == b or c == d) takes the value 1 at the
    edge itself, on the plateau side.
    """
    x = np.asarray(x, dtype=float)
    y = np.ones_like(x)
    if b > a:
        np.minimum(y, (x - a) / (b - a), out=y)
    else:
        y[x < a] = 0.0
    if d > c:
        np.minimum(y, (d - x) / (d - c), out=y)
    else:
        y[x > d] = 0.0
    np.maximum(y, 0.0, out=y)
    if not (b > a or d > c):                 # a crisp interval: keep NaN as NaN
        y[np.isnan(x)] = np.nan
    return y


def _points_error(points) -> str:
    """Return why ``points`` is not a triangle or trapezoid, or '' if it is one."""
    try:
        n = len(points)
    except TypeError:
        return f'points {points!r}: expected a sequence of 3 or 4 numbers'
    if n not in (3, 4):
        return f'points {tuple(points)}: expected 3 (triangle) or 4 (trapezoid), got {n}'
    for v in points:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            return f'points {tuple(points)}: {v!r} is not a number'
        if not math.isfinite(v):
            return f'points {tuple(points)}: {v} is not finite'
    letters = 'abcd'[:n]
    for i in range(n - 1):
        if points[i] > points[i + 1]:
            order = ' <= '.join(letters)
            return (f'points {tuple(points)}: must be ordered {order} '
                    f'({letters[i]} = {points[i]} > {letters[i + 1]} = {points[i + 1]})')
    if points[0] == points[-1]:
        return f'points {tuple(points)}: all equal (the set has no width)'
    return ''


def _result(y: np.ndarray, x):
    return float(y) if np.ndim(x) == 0 else y


def triangle(x, a: float, b: float, c: float):
    """
    Evaluate the paper's triangle f(x; a, b, c).

    0 for x <= a, (x - a)/(b - a) on [a, b], (c - x)/(c - b) on [b, c], 0 for x >= c.
    a == b or b == c makes a shoulder: a vertical edge with the value 1 at its top.

    Parameters
    ----------
    x : float or array_like
        Where to evaluate.
    a, b, c : float
        Left foot, peak, right foot, a <= b <= c, not all equal.

    Returns
    -------
    float or numpy.ndarray
        Membership in [0, 1], shaped like ``x`` (NaN where ``x`` is NaN).

    """
    reason = _points_error((a, b, c))
    if reason:
        raise ValueError(f'triangle: {reason}')
    return _result(_membership(x, a, b, b, c), x)


def trapezoid(x, a: float, b: float, c: float, d: float):
    """
    Evaluate the paper's trapezoid f(x; a, b, c, d).

    0 for x <= a, (x - a)/(b - a) on [a, b], 1 on [b, c], (d - x)/(d - c) on [c, d], 0 for
    x >= d. a == b or c == d makes a shoulder: a vertical edge with the value 1 at its top.

    Parameters
    ----------
    x : float or array_like
        Where to evaluate.
    a, b, c, d : float
        Feet a, d and plateau [b, c], a <= b <= c <= d, not all equal.

    Returns
    -------
    float or numpy.ndarray
        Membership in [0, 1], shaped like ``x`` (NaN where ``x`` is NaN).

    """
    reason = _points_error((a, b, c, d))
    if reason:
        raise ValueError(f'trapezoid: {reason}')
    return _result(_membership(x, a, b, c, d), x)


def membership(x, points: Sequence[float]):
    """Evaluate the triangle (3 points) or trapezoid (4 points) ``points`` at ``x``."""
    reason = _points_error(points)
    if reason:
        raise ValueError(reason)
    return _result(_membership(x, *_corners(points)), x)


# --------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------

def _number(v):
    if isinstance(v, numbers.Real) and not isinstance(v, bool):
        return float(v)
    return v


def _normalized_sets(sets):
    try:
        return tuple((name, tuple(_number(v) for v in points)) for name, points in sets)
    except (TypeError, ValueError):
        return sets                      # validate() names what is wrong


def _normalized_pairs(pairs):
    try:
        return tuple((a, b) for a, b in pairs)
    except (TypeError, ValueError):
        return pairs


def _normalized_range(r):
    try:
        return tuple(_number(v) for v in r)
    except TypeError:
        return r


@dataclass(frozen=True)
class FisConfig:
    """
    A single-input single-output Mamdani FIS; the defaults are the paper's (section 2.2).

    Sequences given as lists are stored as tuples, numbers as floats, so configs compare
    and hash by value.

    Attributes
    ----------
    input_sets, output_sets : tuple of (str, tuple of float)
        Ordered fuzzy sets (name, points): 3 points (a, b, c) = triangle, 4 points
        (a, b, c, d) = trapezoid. Names match ``[A-Za-z][A-Za-z0-9_]*`` (they become ROS
        parameter names) and are unique within their tuple.
    rules : tuple of (str, str)
        (input set, output set) per rule, in order; each input set at most once.
    input_range, output_range : tuple of float
        Universes (lo, hi). The input is clipped to ``input_range``; the centroid is
        taken over ``output_range`` (the parts of the output sets outside it are cut off).
    input_scale : float
        The input s is divided by it (> 0) before clipping: x = clip(s / input_scale).
    defuzzifier : str
        'centroid' (exact, continuous universe) or 'centroid_101' (MATLAB's discrete one).
    allow_unstable : bool
        Accept a FIS that violates x * fuzzy(x) > 0 (the paper's stability argument).

    """

    input_sets: tuple = PAPER_INPUT_SETS
    output_sets: tuple = PAPER_OUTPUT_SETS
    rules: tuple = PAPER_RULES
    input_range: tuple = (-1.0, 1.0)
    output_range: tuple = (-1.0, 1.0)
    input_scale: float = 1.0
    defuzzifier: str = 'centroid'
    allow_unstable: bool = False

    def __post_init__(self):
        object.__setattr__(self, 'input_sets', _normalized_sets(self.input_sets))
        object.__setattr__(self, 'output_sets', _normalized_sets(self.output_sets))
        object.__setattr__(self, 'rules', _normalized_pairs(self.rules))
        object.__setattr__(self, 'input_range', _normalized_range(self.input_range))
        object.__setattr__(self, 'output_range', _normalized_range(self.output_range))
        object.__setattr__(self, 'input_scale', _number(self.input_scale))

    @classmethod
    def paper(cls, **changes) -> 'FisConfig':
        """Return the paper's FIS (sets of Figs. 2-3, rules 1-7), with optional changes."""
        return replace(cls(), **changes)

    def validate(self) -> None:
        """
        Raise ValueError naming the first thing that is wrong.

        Checks the structure (points, ranges, scale, names, rules, defuzzifier), then
        builds the evaluator and checks the stability condition x * fuzzy(x) > 0 for every
        x != 0 of the input universe on a grid of 20001 points plus every breakpoint of
        the surface, unless ``allow_unstable``. Takes a few tens of ms; the evaluator is
        cached, so a :class:`MamdaniFis` of the same config afterwards costs nothing.
        """
        _check_structure(self)
        _build(self)


def _check_range(name: str, r) -> tuple[float, float]:
    try:
        lo, hi = r
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected (lo, hi), got {r!r}') from None
    for v in (lo, hi):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise ValueError(f'{name}: {v!r} is not a finite number')
    if not lo < hi:
        raise ValueError(f'{name}: must be ordered lo < hi, got ({lo}, {hi})')
    return float(lo), float(hi)


def _check_sets(kind: str, sets, universe: tuple[float, float]) -> list[str]:
    if not isinstance(sets, tuple) or not sets:
        raise ValueError(f'{kind}_sets: needs at least one (name, points) set, got {sets!r}')
    names = []
    for item in sets:
        if not (isinstance(item, tuple) and len(item) == 2):
            raise ValueError(f'{kind}_sets: expected (name, points), got {item!r}')
        name, points = item
        if not isinstance(name, str) or not name:
            raise ValueError(f'{kind}_sets: set name {name!r} must be a non-empty string')
        if not _NAME.match(name):
            raise ValueError(f'{kind} set {name!r}: names must match [A-Za-z][A-Za-z0-9_]*'
                             ' (they are ROS parameter names)')
        if name in names:
            raise ValueError(f'{kind}_sets: set name {name!r} appears twice')
        names.append(name)
        reason = _points_error(points)
        if reason:
            raise ValueError(f'{kind} set {name!r}: {reason}')
        lo, hi = universe
        if not max(points[0], lo) < min(points[-1], hi):
            raise ValueError(f'{kind} set {name!r}: points {points} lie outside '
                             f'{kind}_range ({lo}, {hi})')
    return names


def _check_structure(cfg: FisConfig) -> None:
    if not (isinstance(cfg.defuzzifier, str) and cfg.defuzzifier in DEFUZZIFIERS):
        raise ValueError(f'defuzzifier: unknown {cfg.defuzzifier!r}; choose one of '
                         + ', '.join(repr(d) for d in DEFUZZIFIERS))
    in_range = _check_range('input_range', cfg.input_range)
    out_range = _check_range('output_range', cfg.output_range)
    scale = cfg.input_scale
    if (isinstance(scale, bool) or not isinstance(scale, numbers.Real)
            or not math.isfinite(scale) or scale <= 0.0):
        raise ValueError(f'input_scale: must be a finite number > 0, got {scale!r}')
    if not isinstance(cfg.allow_unstable, bool):
        raise ValueError(f'allow_unstable: must be a bool, got {cfg.allow_unstable!r}')
    in_names = _check_sets('input', cfg.input_sets, in_range)
    out_names = _check_sets('output', cfg.output_sets, out_range)
    if not isinstance(cfg.rules, tuple) or not cfg.rules:
        raise ValueError(f'rules: needs at least one (input set, output set) rule, '
                         f'got {cfg.rules!r}')
    seen = set()
    for k, rule in enumerate(cfg.rules):
        if not (isinstance(rule, tuple) and len(rule) == 2
                and all(isinstance(v, str) for v in rule)):
            raise ValueError(f'rules[{k}]: expected (input set, output set), got {rule!r}')
        a, b = rule
        if a not in in_names:
            raise ValueError(f'rules[{k}] {a}->{b}: no input set {a!r} '
                             f'(have {", ".join(in_names)})')
        if b not in out_names:
            raise ValueError(f'rules[{k}] {a}->{b}: no output set {b!r} '
                             f'(have {", ".join(out_names)})')
        if a in seen:
            raise ValueError(f'rules[{k}] {a}->{b}: input set {a!r} already has a rule')
        seen.add(a)


# --------------------------------------------------------------------------------------
# Geometry and the slow references
# --------------------------------------------------------------------------------------

def _edges(corners: np.ndarray):
    """Sloped edges of trapezoids as (set index, base, slope): position = base + h slope."""
    idx, base, slope = [], [], []
    for i, (a, b, c, d) in enumerate(corners):
        if b > a:
            idx.append(i)
            base.append(a)
            slope.append(b - a)
        if d > c:
            idx.append(i)
            base.append(d)
            slope.append(c - d)
    return np.array(idx, dtype=int), np.array(base), np.array(slope)


def _crossings(idx, base, slope):
    """Heights h in (0, 1) and positions where edges of different sets cross."""
    heights, positions = [], []
    for e in range(len(base)):
        for f in range(e + 1, len(base)):
            if idx[e] == idx[f] or slope[e] == slope[f]:
                continue
            h = (base[f] - base[e]) / (slope[e] - slope[f])
            if 0.0 < h < 1.0:
                heights.append(h)
                positions.append(base[e] + h * slope[e])
    return np.array(heights), np.array(positions)


def _mirror(points) -> tuple[float, ...]:
    return tuple(-float(v) for v in reversed(points))


def _is_odd(cfg: FisConfig) -> bool:
    """
    Return whether the FIS is mirror-symmetric, so that fuzzy(-x) = -fuzzy(x) exactly.

    True when both universes are symmetric about 0 and the rules, as pairs of (input
    points, output points), map onto themselves when every set is mirrored.
    """
    lo, hi = cfg.input_range
    ylo, yhi = cfg.output_range
    if lo != -hi or ylo != -yhi:
        return False
    ins, outs = dict(cfg.input_sets), dict(cfg.output_sets)
    pairs = {(tuple(ins[a]), tuple(outs[b])) for a, b in cfg.rules}
    return all((_mirror(p), _mirror(q)) in pairs for p, q in pairs)


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Return num / den, and 0 where den == 0 (no rule fires, or zero area)."""
    out = np.zeros(np.shape(num))
    np.divide(num, den, out=out, where=den > 0.0)
    return out


class _Geometry:
    """The FIS as arrays: rules, output sets, kink candidates; and the two references."""

    def __init__(self, cfg: FisConfig):
        self.lo, self.hi = (float(v) for v in cfg.input_range)
        self.ylo, self.yhi = (float(v) for v in cfg.output_range)
        self.scale = float(cfg.input_scale)
        ins = {name: _corners(points) for name, points in cfg.input_sets}
        out_names = [name for name, _ in cfg.output_sets]
        self.out_corners = np.array([_corners(p) for _, p in cfg.output_sets])
        self.rule_corners = np.array([ins[a] for a, _ in cfg.rules])
        self.rule_out = np.array([out_names.index(b) for _, b in cfg.rules], dtype=int)
        self.n_out = len(out_names)
        self.odd = _is_odd(cfg)
        ylo, yhi = self.ylo, self.yhi

        # Output side. The aggregated set's breakpoints are among: the sets' vertices, the
        # universe's ends, crossings of two edges (fixed) and the points where a clip level
        # w_j meets an edge (moving); only edges overlapping set j's support can meet it.
        eidx, ebase, eslope = _edges(self.out_corners)
        cross_h, cross_y = _crossings(eidx, ebase, eslope)
        fixed = np.concatenate([self.out_corners.ravel(), [ylo, yhi], cross_y])
        self.fixed_y = np.unique(fixed[(fixed >= ylo) & (fixed <= yhi)])
        pj, pb, ps = [], [], []
        for j, (a, _, _, d) in enumerate(self.out_corners):
            for e in range(len(ebase)):
                e_lo, e_hi = sorted((ebase[e], ebase[e] + eslope[e]))
                if e_lo <= d and e_hi >= a:
                    pj.append(j)
                    pb.append(ebase[e])
                    ps.append(eslope[e])
        self.clip_set = np.array(pj, dtype=int)
        self.clip_base = np.array(pb)
        self.clip_slope = np.array(ps)
        # Levels at which the aggregated set changes shape: 1, edge-edge crossing heights,
        # and the edges' heights on the vertical lines: the universe's ends and the
        # vertical edges (shoulders) of the output sets.
        levels = [1.0] + [h for h, y in zip(cross_h, cross_y) if ylo < y < yhi]
        verticals = [ylo, yhi]
        for a, b, c, d in self.out_corners:
            verticals += [v for v, w in ((a, b), (d, c)) if v == w and ylo < v < yhi]
        for y in verticals:
            h = (y - ebase) / eslope
            levels.extend(h[(h > 0.0) & (h < 1.0)])
        self.levels_exact = np.unique(levels)

        # The discrete defuzzifier's samples; every sampled membership value is a level.
        self.y101 = np.linspace(ylo, yhi, N_SAMPLES_101)
        self.mu101 = np.array([_membership(self.y101, *c) for c in self.out_corners])
        # A sample that is a vertex up to the rounding of linspace gets the vertex's value
        # (0 or 1), not a 1e-16 residue that would be a level of its own.
        self.mu101[self.mu101 < 1e-12] = 0.0
        self.mu101[self.mu101 > 1.0 - 1e-12] = 1.0
        m = self.mu101.ravel()
        self.levels_101 = np.unique(np.concatenate([[1.0], m[(m > 0.0) & (m < 1.0)]]))

        # Input side: the rules' edges and where two of them cross (w_r = w_s).
        ridx, self.rule_base, self.rule_slope = _edges(self.rule_corners)
        _, cross_x = _crossings(ridx, self.rule_base, self.rule_slope)
        self.fixed_x = np.concatenate([self.rule_corners.ravel(), [self.lo, self.hi],
                                       cross_x])

    def x_candidates(self, levels: np.ndarray) -> np.ndarray:
        """Return the sorted kink candidates in x for the given output levels."""
        h = np.concatenate([levels, [0.0, 1.0]])
        at_levels = (self.rule_base[:, None] + h[None, :] * self.rule_slope[:, None]).ravel()
        xs = np.concatenate([self.fixed_x, at_levels])
        return np.unique(xs[(xs >= self.lo) & (xs <= self.hi)])

    def normalize(self, s) -> np.ndarray:
        """Return x = clip(s / input_scale, input_range) as an array."""
        return np.clip(np.asarray(s, dtype=float) / self.scale, self.lo, self.hi)

    def firing(self, x: np.ndarray) -> np.ndarray:
        """Return the firing strengths, shape (len(x), number of rules)."""
        x = np.asarray(x, dtype=float).ravel()
        return np.stack([_membership(x, *c) for c in self.rule_corners], axis=1)

    def clip_levels(self, x: np.ndarray) -> np.ndarray:
        """Return each output set's clip level (max over its rules), shape (n, sets)."""
        w = self.firing(x)
        levels = np.zeros((w.shape[0], self.n_out))
        for r, j in enumerate(self.rule_out):
            np.maximum(levels[:, j], w[:, r], out=levels[:, j])
        return levels

    def _aggregate(self, y: np.ndarray, levels: np.ndarray, active) -> np.ndarray:
        """Return M(y) = max_j min(level_j, mu_j(y)); y shape (n, k), levels (n, sets)."""
        agg = np.zeros_like(y)
        for j in active:
            clipped = np.minimum(levels[:, j:j + 1], _membership(y, *self.out_corners[j]))
            np.maximum(agg, clipped, out=agg)
        return agg

    def exact_nd(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return int y M dy and int M dy over the output universe, for each (clipped) x.

        Per x: all candidate breakpoints of M (vertices, universe ends, edge-edge
        crossings, clip-level/edge intersections), sorted; M is linear between two
        consecutive ones, so it is evaluated at the two inner third-points of each piece,
        extrapolated to the piece's ends (one-sided limits, so vertical edges are exact)
        and integrated in closed form.
        """
        x = np.asarray(x, dtype=float).ravel()
        num = np.empty(x.size)
        den = np.empty(x.size)
        for start in range(0, x.size, _CHUNK):
            sl = slice(start, start + _CHUNK)
            levels = self.clip_levels(x[sl])
            active = [j for j in range(self.n_out) if levels[:, j].any()]
            moving = self.clip_base + levels[:, self.clip_set] * self.clip_slope
            np.clip(moving, self.ylo, self.yhi, out=moving)
            fixed = np.broadcast_to(self.fixed_y, (levels.shape[0], self.fixed_y.size))
            pts = np.sort(np.concatenate([fixed, moving], axis=1), axis=1)
            u, v = pts[:, :-1], pts[:, 1:]
            h = v - u
            m1 = self._aggregate(u + h / 3.0, levels, active)
            m2 = self._aggregate(u + 2.0 * h / 3.0, levels, active)
            mu = 2.0 * m1 - m2
            mv = 2.0 * m2 - m1
            den[sl] = np.sum(h * (mu + mv), axis=1) * 0.5
            num[sl] = np.sum(h * (u * (2.0 * mu + mv) + v * (mu + 2.0 * mv)), axis=1) / 6.0
        return num, den

    def discrete_nd(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return sum y_k M(y_k) and sum M(y_k) on the 101 output samples, for each x."""
        x = np.asarray(x, dtype=float).ravel()
        num = np.empty(x.size)
        den = np.empty(x.size)
        for start in range(0, x.size, 8 * _CHUNK):
            sl = slice(start, start + 8 * _CHUNK)
            levels = self.clip_levels(x[sl])
            agg = np.max(np.minimum(levels[:, :, None], self.mu101[None, :, :]), axis=1)
            num[sl] = agg @ self.y101
            den[sl] = agg.sum(axis=1)
        return num, den


# --------------------------------------------------------------------------------------
# The fast path: piecewise rational table
# --------------------------------------------------------------------------------------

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
    ref_c = _ratio(num_c, den_c)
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


class _Table:
    """fuzzy(x) for the normalised input x: per segment, two cubics; per kink, a value."""

    def __init__(self, geometry: _Geometry, defuzzifier: str):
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
        self.point_values = _ratio(*ref(self.breaks))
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


@functools.lru_cache(maxsize=16)
def _build(config: FisConfig) -> tuple[_Geometry, _Table]:
    """
    Build the geometry and the table of a structurally valid config; check the sign.

    Cached by value (configs are frozen and hashable; tables are never modified), so that
    ``validate()`` followed by ``MamdaniFis(config)`` builds once. Failures are not cached.
    """
    geometry = _Geometry(config)
    table = _Table(geometry, config.defuzzifier)
    if not config.allow_unstable:
        _check_sign(geometry, table)
    return geometry, table


def _check_sign(geometry: _Geometry, table: _Table) -> None:
    """Raise ValueError at the first x != 0 where x * fuzzy(x) > 0 fails."""
    lo, hi = geometry.lo, geometry.hi
    grid = lo + (hi - lo) * (np.arange(_SIGN_GRID) / (_SIGN_GRID - 1.0))
    grid[np.abs(grid) < 1e-12 * (hi - lo)] = 0.0              # the grid's own zero
    xs = np.unique(np.concatenate([grid, table.breaks]))
    xs = xs[xs != 0.0]
    f = table.eval_array(xs)
    bad = ~(xs * f > 0.0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f'stability condition x * fuzzy(x) > 0 fails at x = {xs[i]:.9g} '
            f'(x = s / input_scale), where fuzzy(x) = {f[i]:.9g}; '
            'change the sets or set allow_unstable')


# --------------------------------------------------------------------------------------
# The evaluator
# --------------------------------------------------------------------------------------

class MamdaniFis:
    """
    The FIS of a :class:`FisConfig`, built once, then evaluated on the control path.

    Building validates the config (ValueError with the reason) and tabulates the
    configured defuzzifier exactly (see the module docstring); this takes a few tens of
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
        _check_structure(config)
        self.config = config
        self._geometry, self._table = _build(config)
        self.fit_error = self._table.fit_error
        t = self._table
        self._hot = (t.odd, t.lo, t.hi, self._geometry.scale, t.break_list, t.rows,
                     t.value_list, t.value_list[0], t.value_list[-1])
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
        odd, lo, hi, scale, breaks, rows, values, v_lo, v_hi = self._hot
        x = float(x) / scale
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
        odd, lo, hi, scale, breaks, rows, values, v_lo, v_hi = self._hot
        i = 0
        for x in s.tolist():
            x /= scale
            sign = 1.0
            if odd and x < 0.0:
                x, sign = -x, -1.0
            if x <= lo:
                y = v_lo
            elif x >= hi:
                y = v_hi
            else:
                k = bisect_right(breaks, x) - 1
                if x == breaks[k]:
                    y = values[k]
                else:
                    x0, iw, n3, n2, n1, n0, d3, d2, d1, d0 = rows[k]
                    t = (x - x0) * iw
                    y = ((((n3 * t + n2) * t + n1) * t + n0)
                         / (((d3 * t + d2) * t + d1) * t + d0))
            out[i] = sign * y
            i += 1
        return out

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
        return _result(_ratio(*g.exact_nd(g.normalize(x))).reshape(np.shape(x)), x)

    def discrete_centroid_101(self, x) -> Union[float, np.ndarray]:
        """
        Return MATLAB's discrete centroid at raw input(s) x (slow reference).

        sum_k y_k M(y_k) / sum_k M(y_k) on the 101 points y_k = linspace(output_range);
        0.0 where the sum is zero.
        """
        g = self._geometry
        return _result(_ratio(*g.discrete_nd(g.normalize(x))).reshape(np.shape(x)), x)
