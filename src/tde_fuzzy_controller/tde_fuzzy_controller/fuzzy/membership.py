"""
Membership functions of the paper: triangles and trapezoids (a shoulder is a vertical edge).

:func:`triangle`, :func:`trapezoid` and :func:`membership` validate their points and
return a float for a scalar input; :func:`trapezoid_array` is the unchecked array kernel
the FIS evaluates with.
"""

from __future__ import annotations

import math
import numbers
from typing import Sequence, Union

import numpy as np

__all__ = ['corners', 'is_real', 'membership', 'points_error', 'scalar_or_array', 'trapezoid',
           'trapezoid_array', 'triangle']


def is_real(v) -> bool:
    """Return whether ``v`` is a real number and not a bool (float and int first: fast)."""
    # The ABC check costs ~1 us a call; a live FIS change checks ~1000 numbers, in the
    # thread that holds the interpreter the control thread needs (README, Live tuning).
    return type(v) in (float, int) or (isinstance(v, numbers.Real) and not isinstance(v, bool))


def corners(points: Sequence[float]) -> tuple[float, float, float, float]:
    """Return (a, b, c, d) of a set; a triangle (a, b, c) is the trapezoid (a, b, b, c)."""
    if len(points) == 3:
        a, b, c = points
        return float(a), float(b), float(b), float(c)
    a, b, c, d = points
    return float(a), float(b), float(c), float(d)


def trapezoid_array(x, a: float, b: float, c: float, d: float) -> np.ndarray:
    """
    Evaluate the trapezoid f(x; a, b, c, d) of the paper on an array (b == c: triangle).

    The points are not checked (see :func:`points_error`); the result is an array shaped
    like ``x``.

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


def points_error(points) -> str:
    """
    Return why ``points`` is not a triangle or trapezoid, or '' if it is one.

    A triangle is 3 finite numbers a <= b <= c, a trapezoid 4, a <= b <= c <= d; not all
    equal. The reason starts with ``points (...)``.
    """
    try:
        n = len(points)
    except TypeError:
        return f'points {points!r}: expected a sequence of 3 or 4 numbers'
    if n not in (3, 4):
        return f'points {tuple(points)}: expected 3 (triangle) or 4 (trapezoid), got {n}'
    for v in points:
        if not is_real(v):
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


def scalar_or_array(y: np.ndarray, x) -> Union[float, np.ndarray]:
    """Return ``y`` as a float if the input ``x`` was a scalar, else the array itself."""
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
    reason = points_error((a, b, c))
    if reason:
        raise ValueError(f'triangle: {reason}')
    return scalar_or_array(trapezoid_array(x, a, b, b, c), x)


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
    reason = points_error((a, b, c, d))
    if reason:
        raise ValueError(f'trapezoid: {reason}')
    return scalar_or_array(trapezoid_array(x, a, b, c, d), x)


def membership(x, points: Sequence[float]):
    """Evaluate the triangle (3 points) or trapezoid (4 points) ``points`` at ``x``."""
    reason = points_error(points)
    if reason:
        raise ValueError(reason)
    return scalar_or_array(trapezoid_array(x, *corners(points)), x)
