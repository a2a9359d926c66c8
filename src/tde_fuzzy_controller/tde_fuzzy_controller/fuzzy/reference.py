"""
The slow references of the FIS, straight from the definition, and its geometry.

For the normalised input x, the rules fire with w_r = mu_A_r(x), and the aggregated output
set is M(y) = max_r min(w_r, mu_B_r(y)) on the output universe. Its two centroids:

- exact: int y M(y) dy / int M(y) dy, integrated in closed form between all kinks of M;
- 101-point: sum y_k M(y_k) / sum M(y_k) on y_k = linspace(output_range, 101), what MATLAB's
  evalfis computes for 'centroid'.

Both are 0.0 where the denominator is 0 (no rule fires, or zero area). :class:`Geometry`
also lists where in x the surface can kink, which the fast table (:mod:`.table`) needs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from tde_fuzzy_controller.fuzzy.membership import corners, trapezoid_array

if TYPE_CHECKING:                        # annotations only: config imports the table, us
    from tde_fuzzy_controller.fuzzy.config import FisConfig

__all__ = ['N_SAMPLES_101', 'Geometry', 'ratio']

#: Number of output samples of the 'centroid_101' defuzzifier (MATLAB's default).
N_SAMPLES_101 = 101

_CHUNK = 2048               # inputs per block of the vectorised exact reference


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


def ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Return num / den, and 0 where den == 0 (no rule fires, or zero area): a centroid."""
    out = np.zeros(np.shape(num))
    np.divide(num, den, out=out, where=den > 0.0)
    return out


class Geometry:
    """
    The FIS as arrays: rules, output sets, kink candidates; and the two references.

    Built from a structurally valid config (:func:`~.config.check_structure`). Works on
    the normalised input x = clip(s / input_scale, input_range) (:meth:`normalize`).
    :meth:`exact_nd` and :meth:`discrete_nd` return the numerator and the denominator of
    the two centroids; :func:`ratio` divides them.
    """

    def __init__(self, cfg: FisConfig):
        self.lo, self.hi = (float(v) for v in cfg.input_range)
        self.ylo, self.yhi = (float(v) for v in cfg.output_range)
        self.scale = float(cfg.input_scale)
        ins = {name: corners(points) for name, points in cfg.input_sets}
        out_names = [name for name, _ in cfg.output_sets]
        self.out_corners = np.array([corners(p) for _, p in cfg.output_sets])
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
        self.mu101 = np.array([trapezoid_array(self.y101, *c) for c in self.out_corners])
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
        return np.stack([trapezoid_array(x, *c) for c in self.rule_corners], axis=1)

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
            clipped = np.minimum(levels[:, j:j + 1], trapezoid_array(y, *self.out_corners[j]))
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
