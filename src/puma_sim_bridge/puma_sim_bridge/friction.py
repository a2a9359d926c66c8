"""
Implicit, velocity-level joint friction for a few dynamically coupled joints.

The friction law per joint ``i`` (torques in N m, velocities in rad/s) is

* sliding (``v != 0``): ``f = -sign(v) * Fk(|v|)`` with the Stribeck curve
  ``Fk(s) = Fc + (Fs - Fc) * exp(-(s / vs)**2)``;
* sticking (``v == 0``): any ``|f| <= Fs`` (set-valued).

``Fc`` is the Coulomb level, ``Fs >= Fc`` the stiction (breakaway) level and ``vs`` the
Stribeck velocity.  Viscous friction is *not* handled here: it is smooth and the caller
adds it explicitly.

One time step of length ``dt`` of a semi-implicit Euler integrator gives the next joint
velocity as ``v_next = v_free + dt * Minv @ (f + l)`` where ``v_free`` is the velocity the
joints would have without friction, ``Minv`` the inverse joint-space inertia (including
the reflected rotor inertia) and ``l`` an optional joint-limit reaction.  The solver finds
``f`` (and ``l``) such that the friction law holds at ``v_next``, i.e. fully implicitly:

* with ``c = dt * Minv[i, i]`` and ``a`` the velocity joint ``i`` would reach without its own
  friction: if ``|a| <= c * Fs`` the joint sticks, ``f = -a / c`` and ``v_next = 0``;
* otherwise it slides and ``u = |v_next| > 0`` solves ``u + c * Fk(u) = |a|`` (a scalar,
  bracketed Newton solve), ``f = -sign(a) * Fk(u)``.  The friction therefore never
  reverses the velocity within a step.

Because ``Fk(0) = Fs`` the stick bound of the implicit law is the stiction level, both for
a joint already at rest and for one that comes to rest in this step.  There is no tanh
smoothing and no Karnopp velocity band, so the stick duration does not depend on the step
size beyond one step.

The coupling through the off-diagonal terms of ``Minv`` is resolved by projected
Gauss-Seidel sweeps over the joints, warm-started from the previous step's solution.

Joint position limits are treated in the same sweep as one-sided velocity bounds
``v_lower <= v_next <= v_upper`` (an inelastic stop): after friction, a joint whose
velocity would leave the bounds gets the limit reaction that puts it exactly on the bound.

Everything here is plain Python floats (no numpy, no pybullet): on 3-vectors plain floats
are several times faster than numpy.  The three-joint solve has a C twin, bit for bit the
same (:mod:`puma_sim_bridge.native`), which a solver of three joints uses when it is built.
"""

import math
from typing import Optional, Sequence, Tuple, Union

from puma_sim_bridge import native

__all__ = ['FrictionSolver', 'kinetic_friction_level', 'sliding_speed']

FloatTuple = Tuple[float, ...]


def kinetic_friction_level(speed: float, coulomb: float, stiction: float,
                           stribeck_velocity: float) -> float:
    """
    Return the magnitude of the sliding friction at a given speed (Stribeck curve).

    Parameters
    ----------
    speed : float
        Absolute joint velocity, rad/s (the sign is ignored).
    coulomb : float
        Coulomb friction level ``Fc``, N m.
    stiction : float
        Stiction (breakaway) level ``Fs >= Fc``, N m.
    stribeck_velocity : float
        Stribeck velocity ``vs > 0``, rad/s.

    Returns
    -------
    float
        ``Fc + (Fs - Fc) * exp(-(speed / vs)**2)``, N m (non-negative).

    """
    r = speed / stribeck_velocity
    return coulomb + (stiction - coulomb) * math.exp(-r * r)


def sliding_speed(a_abs: float, c: float, coulomb: float, stiction: float,
                  stribeck_velocity: float) -> float:
    """
    Solve the implicit sliding equation ``u + c * Fk(u) = a_abs`` for ``u > 0``.

    Parameters
    ----------
    a_abs : float
        Absolute velocity the joint would reach without its own friction, rad/s.  Must be
        larger than ``c * stiction`` (otherwise the joint sticks and there is no root).
    c : float
        Velocity change per unit friction torque in one step, ``dt * Minv[i, i]``,
        rad/s per N m (> 0).
    coulomb, stiction : float
        Friction levels ``Fc <= Fs``, N m.
    stribeck_velocity : float
        Stribeck velocity, rad/s (> 0).

    Returns
    -------
    float
        The speed at the end of the step, rad/s, in ``(0, a_abs - c * Fc]``.

    Notes
    -----
    Bracketed Newton iteration on ``[0, a_abs - c * Fc]``; the left end has a negative
    residual and the right end a non-negative one, so a root always exists.  It is unique
    when ``1 - c * max|Fk'| > 0``, i.e. ``c * (Fs - Fc) * 0.858 / vs < 1``, which holds by a
    wide margin for the AT2 stand-in at substeps up to 1 ms.

    """
    return _slide(a_abs, c, coulomb, stiction, stribeck_velocity)[0]


def _slide(a_abs: float, c: float, coulomb: float, stiction: float,
           vs: float) -> Tuple[float, float]:
    """Return ``(u, Fk(u))`` with ``u + c * Fk(u) = a_abs`` (see :func:`sliding_speed`)."""
    hi = a_abs - c * coulomb
    dfs = stiction - coulomb
    if dfs <= 0.0:
        return hi, coulomb
    inv_vs = 1.0 / vs
    r = hi * inv_vs
    if r > 6.0:
        # Far beyond the Stribeck velocity: exp(-r^2) < 2.4e-16, one correction is exact to
        # rounding (the residual's slope is 1 to within 1e-14 there).
        level = coulomb + dfs * math.exp(-r * r)
        return a_abs - c * level, level
    lo = 0.0
    u = hi
    for _ in range(60):
        r = u * inv_vs
        e = math.exp(-r * r)
        level = coulomb + dfs * e
        phi = u + c * level - a_abs
        if phi == 0.0:
            return u, level
        if phi > 0.0:
            hi = u
        else:
            lo = u
        dphi = 1.0 - 2.0 * c * dfs * e * r * inv_vs
        if dphi > 0.0:
            un = u - phi / dphi
            if not lo < un < hi:
                un = 0.5 * (lo + hi)
        else:
            un = 0.5 * (lo + hi)
        if abs(un - u) <= 1e-15 * u:
            r = un * inv_vs
            return un, coulomb + dfs * math.exp(-r * r)
        u = un
    return u, level


def _as_floats(name: str, values: Sequence[float], n: int) -> FloatTuple:
    try:
        out = tuple(float(x) for x in values)
    except TypeError as exc:
        raise ValueError(f'{name}: expected a sequence of {n} numbers') from exc
    if len(out) != n:
        raise ValueError(f'{name}: expected {n} values, got {len(out)}')
    if not all(math.isfinite(x) for x in out):
        raise ValueError(f'{name}: values must be finite, got {out}')
    return out


class FrictionSolver:
    """
    Implicit Coulomb + Stribeck + stiction friction (and limit stops) for n joints.

    Parameters
    ----------
    coulomb : sequence of float
        Coulomb friction level per joint ``Fc``, N m (>= 0).
    stiction : sequence of float
        Stiction (breakaway) level per joint ``Fs``, N m (>= ``coulomb``).
    stribeck_velocity : float or sequence of float
        Stribeck velocity ``vs``, rad/s (> 0): one for every joint, or one per joint.
    enabled : bool, optional
        ``False`` turns Coulomb/stiction/Stribeck friction off (limit stops still work).
    max_sweeps : int, optional
        Maximum number of Gauss-Seidel sweeps per solve.
    velocity_tolerance : float, optional
        Sweeps stop when no joint velocity changed by more than this, rad/s.

    Notes
    -----
    With three joints and the C extension in use (:mod:`puma_sim_bridge.native`), the
    solve, its warm start and the statistics are the extension's ``Solver3``, which computes
    the same bits as :meth:`_solve3`.

    """

    def __init__(self, coulomb: Sequence[float], stiction: Sequence[float],
                 stribeck_velocity: Union[float, Sequence[float]], enabled: bool = True,
                 max_sweeps: int = 100,
                 velocity_tolerance: float = 1e-13) -> None:
        fc = tuple(float(x) for x in coulomb)
        n = len(fc)
        if n == 0:
            raise ValueError('coulomb: need at least one joint')
        fc = _as_floats('coulomb', fc, n)
        fs = _as_floats('stiction', stiction, n)
        if any(x < 0.0 for x in fc):
            raise ValueError(f'coulomb: must be >= 0, got {fc}')
        if any(s < c for s, c in zip(fs, fc)):
            raise ValueError(f'stiction: must be >= coulomb, got {fs} < {fc}')
        if isinstance(stribeck_velocity, (int, float)):
            vs = (float(stribeck_velocity),) * n
        else:
            vs = _as_floats('stribeck_velocity', stribeck_velocity, n)
        if not all(math.isfinite(x) and x > 0.0 for x in vs):
            raise ValueError(f'stribeck_velocity: must be finite and > 0, got {vs}')
        if int(max_sweeps) < 1:
            raise ValueError(f'max_sweeps: must be >= 1, got {max_sweeps}')
        if not (velocity_tolerance >= 0.0):
            raise ValueError(f'velocity_tolerance: must be >= 0, got {velocity_tolerance}')
        self._n = n
        self._fc = fc
        self._fs = fs
        self._vs = vs
        self._enabled = bool(enabled)
        self._max_sweeps = int(max_sweeps)
        self._tol = float(velocity_tolerance)
        self._f = [0.0] * n
        self._l = [0.0] * n
        self._sweeps = 0
        self._converged = True
        fast3 = native.fast3() if n == 3 else None
        #: The extension's solver (the C path) or None (the Python path).
        self.native = None if fast3 is None else fast3.Solver3(
            fc, fs, vs, self._enabled, self._max_sweeps, self._tol)
        if self.native is not None:
            # The C solve in place of the Python one, for solve() and the hot path alike.
            self._solve3 = self.solve3 = self.native.solve

    @property
    def last_sweeps(self) -> int:
        """Return the Gauss-Seidel sweeps used by the last :meth:`solve`."""
        return self._sweeps if self.native is None else self.native.last_sweeps

    @property
    def last_converged(self) -> bool:
        """Return whether the last :meth:`solve` met the tolerance within ``max_sweeps``."""
        return self._converged if self.native is None else self.native.last_converged

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return self._n

    @property
    def enabled(self) -> bool:
        """Return whether Coulomb/stiction/Stribeck friction is active."""
        return self._enabled

    def reset(self) -> None:
        """Forget the warm start (the previous step's friction and limit torques)."""
        n = self._n
        self._f = [0.0] * n
        self._l = [0.0] * n
        self._sweeps = 0
        self._converged = True
        if self.native is not None:
            self.native.reset()

    def solve(self, minv: Sequence[Sequence[float]], v_free: Sequence[float], dt: float,
              v_lower: Optional[Sequence[float]] = None,
              v_upper: Optional[Sequence[float]] = None
              ) -> Tuple[FloatTuple, FloatTuple, FloatTuple]:
        """
        Compute this step's friction (and limit) torques, fully implicitly.

        Parameters
        ----------
        minv : n x n sequence of float
            Inverse joint-space inertia (symmetric, positive definite), 1/(kg m^2).
        v_free : sequence of float
            Joint velocities at the end of the step without friction and limit torques,
            rad/s.
        dt : float
            Step length, s (> 0).
        v_lower, v_upper : sequence of float, optional
            Bounds on the end-of-step velocity from the joint position limits, rad/s
            (``v_lower <= 0 <= v_upper`` is expected).  ``None`` means unbounded.

        Returns
        -------
        friction : tuple of float
            Coulomb/Stribeck/stiction torque on each joint, N m (sign: as it acts on the
            joint).  All zeros when friction is disabled.
        limit : tuple of float
            Joint-limit reaction torque, N m (zero when no bound is active).
        v_next : tuple of float
            End-of-step velocities ``v_free + dt * Minv @ (friction + limit)``, rad/s.

        """
        n = self._n
        if len(minv) != n or len(v_free) != n:
            raise ValueError(f'minv and v_free must have {n} joints')
        inf = math.inf
        lo = (-inf,) * n if v_lower is None else tuple(v_lower)
        hi = (inf,) * n if v_upper is None else tuple(v_upper)
        if n == 3:
            return self._solve3(minv, v_free, float(dt), lo, hi)
        return self._solve_n(minv, v_free, float(dt), lo, hi)

    def _project(self, i: int, a: float, c: float, lo: float,
                 hi: float) -> Tuple[float, float]:
        """Return (friction, limit) of joint i given its velocity a without them."""
        if self._enabled:
            fs = self._fs[i]
            if a <= c * fs and a >= -c * fs:
                # Sticks: v_next = 0, which is always inside [lo, hi].
                return -a / c, 0.0
            fc = self._fc[i]
            if a > 0.0:
                f = -_slide(a, c, fc, fs, self._vs[i])[1]
            else:
                f = _slide(-a, c, fc, fs, self._vs[i])[1]
        else:
            f = 0.0
        v = a + c * f
        if v > hi:
            return f, (hi - v) / c
        if v < lo:
            return f, (lo - v) / c
        return f, 0.0

    def _solve3(self, minv: Sequence[Sequence[float]], v_free: Sequence[float], dt: float,
                lo: Sequence[float], hi: Sequence[float]
                ) -> Tuple[FloatTuple, FloatTuple, FloatTuple]:
        """Unrolled Gauss-Seidel for three joints (the hot path)."""
        (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = minv
        w00 = dt * m00
        w01 = dt * m01
        w02 = dt * m02
        w10 = dt * m10
        w11 = dt * m11
        w12 = dt * m12
        w20 = dt * m20
        w21 = dt * m21
        w22 = dt * m22
        f0, f1, f2 = self._f
        l0, l1, l2 = self._l
        p0 = f0 + l0
        p1 = f1 + l1
        p2 = f2 + l2
        # Warm start: the previous step's impulses applied to the free velocities.
        v0 = v_free[0] + w00 * p0 + w01 * p1 + w02 * p2
        v1 = v_free[1] + w10 * p0 + w11 * p1 + w12 * p2
        v2 = v_free[2] + w20 * p0 + w21 * p1 + w22 * p2
        lo0, lo1, lo2 = lo
        hi0, hi1, hi2 = hi
        project = self._project
        tol = self._tol
        converged = False
        sweeps = 0
        while sweeps < self._max_sweeps:
            sweeps += 1
            change = 0.0
            # joint 0
            p_old = f0 + l0
            f0, l0 = project(0, v0 - w00 * p_old, w00, lo0, hi0)
            dp = f0 + l0 - p_old
            if dp != 0.0:
                v0 += w00 * dp
                v1 += w10 * dp
                v2 += w20 * dp
                change = abs(w00 * dp)
            # joint 1
            p_old = f1 + l1
            f1, l1 = project(1, v1 - w11 * p_old, w11, lo1, hi1)
            dp = f1 + l1 - p_old
            if dp != 0.0:
                v0 += w01 * dp
                v1 += w11 * dp
                v2 += w21 * dp
                dv = abs(w11 * dp)
                if dv > change:
                    change = dv
            # joint 2
            p_old = f2 + l2
            f2, l2 = project(2, v2 - w22 * p_old, w22, lo2, hi2)
            dp = f2 + l2 - p_old
            if dp != 0.0:
                v0 += w02 * dp
                v1 += w12 * dp
                v2 += w22 * dp
                dv = abs(w22 * dp)
                if dv > change:
                    change = dv
            if change <= tol:
                converged = True
                break
        self._f = [f0, f1, f2]
        self._l = [l0, l1, l2]
        self._sweeps = sweeps
        self._converged = converged
        return (f0, f1, f2), (l0, l1, l2), (v0, v1, v2)

    #: The three-joint hot path without :meth:`solve`'s checks: ``minv`` a 3 x 3 nested
    #: sequence, ``v_free``, ``lo``, ``hi`` 3-tuples, ``dt`` a float (the simulator's substep).
    solve3 = _solve3

    def _solve_n(self, minv: Sequence[Sequence[float]], v_free: Sequence[float], dt: float,
                 lo: Sequence[float], hi: Sequence[float]
                 ) -> Tuple[FloatTuple, FloatTuple, FloatTuple]:
        """Gauss-Seidel for any number of joints (same algorithm as _solve3)."""
        n = self._n
        w = [[dt * float(x) for x in row] for row in minv]
        v = [float(x) for x in v_free]
        f = self._f
        lim = self._l
        for j in range(n):
            pj = f[j] + lim[j]
            if pj != 0.0:
                for i in range(n):
                    v[i] += w[i][j] * pj
        project = self._project
        tol = self._tol
        converged = False
        sweeps = 0
        while sweeps < self._max_sweeps:
            sweeps += 1
            change = 0.0
            for i in range(n):
                c = w[i][i]
                p_old = f[i] + lim[i]
                f[i], lim[i] = project(i, v[i] - c * p_old, c, lo[i], hi[i])
                dp = f[i] + lim[i] - p_old
                if dp != 0.0:
                    for k in range(n):
                        v[k] += w[k][i] * dp
                    dv = abs(c * dp)
                    if dv > change:
                        change = dv
            if change <= tol:
                converged = True
                break
        self._sweeps = sweeps
        self._converged = converged
        return tuple(f), tuple(lim), tuple(v)
