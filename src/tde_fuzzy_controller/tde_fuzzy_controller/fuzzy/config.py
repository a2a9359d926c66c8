"""
The FIS's configuration: :class:`FisConfig`, the paper's sets and rules, structural checks.

:func:`check_structure` checks what can be checked without building the FIS (points,
ranges, names, rules, ...); :meth:`FisConfig.validate` adds the stability condition, which
needs the built surface (:mod:`.table`). Both raise :class:`~.errors.FisError`, whose path
names the field.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, replace
import functools
import math
import re

from tde_fuzzy_controller.fuzzy.errors import FisError
from tde_fuzzy_controller.fuzzy.membership import is_real, points_error
from tde_fuzzy_controller.fuzzy.table import build

__all__ = ['DEFUZZIFIERS', 'PAPER_INPUT_SETS', 'PAPER_OUTPUT_SETS', 'PAPER_RULES', 'SET_NAME',
           'FisConfig', 'check_structure', 'is_set_name']

#: Defuzzifiers by the name of ``FisConfig.defuzzifier``: the exact centroid over the
#: continuous output universe, and MATLAB evalfis' discrete centroid on 101 points.
DEFUZZIFIERS = ('centroid', 'centroid_101')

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

#: What a set name must match: the names become ROS parameter names (fis.input.NAME).
SET_NAME = r'[A-Za-z][A-Za-z0-9_]*'

_SET_NAME = re.compile(SET_NAME + r'\Z')


def is_set_name(name) -> bool:
    """Return whether ``name`` is a str that matches :data:`SET_NAME`."""
    return isinstance(name, str) and _SET_NAME.match(name) is not None


def _number(v):
    if is_real(v):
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
        paper = _paper(cls)   # built and checked once: a config is immutable
        return replace(paper, **changes) if changes else paper

    def validate(self) -> None:
        """
        Raise :class:`~.errors.FisError` at the first thing that is wrong.

        Checks the structure (points, ranges, scale, names, rules, defuzzifier), then
        builds the evaluator and checks the stability condition x * fuzzy(x) > 0 for every
        x != 0 of the input universe on a grid of 20001 points plus every breakpoint of
        the surface, unless ``allow_unstable``. Takes a few tens of ms; the evaluator is
        cached, so a :class:`MamdaniFis` of the same config afterwards costs nothing.
        """
        check_structure(self)
        build(self)


def _check_range(name: str, r) -> tuple[float, float]:
    try:
        lo, hi = r
    except (TypeError, ValueError):
        raise FisError((name,), f'expected (lo, hi), got {r!r}') from None
    for v in (lo, hi):
        if not is_real(v) or not math.isfinite(v):
            raise FisError((name,), f'{v!r} is not a finite number')
    if not lo < hi:
        raise FisError((name,), f'must be ordered lo < hi, got ({lo}, {hi})')
    return float(lo), float(hi)


def _check_sets(kind: str, sets, universe: tuple[float, float]) -> list[str]:
    field = f'{kind}_sets'
    if not isinstance(sets, tuple) or not sets:
        raise FisError((field,), f'needs at least one (name, points) set, got {sets!r}')
    names = []
    for item in sets:
        if not (isinstance(item, tuple) and len(item) == 2):
            raise FisError((field,), f'expected (name, points), got {item!r}')
        name, points = item
        if not isinstance(name, str) or not name:
            raise FisError((field,), f'set name {name!r} must be a non-empty string')
        if not is_set_name(name):
            raise FisError((kind, name), f'names must match {SET_NAME} (they are ROS '
                                         'parameter names)')
        if name in names:
            raise FisError((field,), f'set name {name!r} appears twice')
        names.append(name)
        reason = points_error(points)
        if reason:
            raise FisError((kind, name), reason)
        lo, hi = universe
        if not max(points[0], lo) < min(points[-1], hi):
            raise FisError((kind, name), f'points {points} lie outside {kind}_range '
                                         f'({lo}, {hi})')
    return names


@functools.lru_cache(maxsize=None)
def _paper(cls: type) -> FisConfig:
    return cls()


# The last configs that passed check_structure, by identity (a config is immutable): the
# parameter parser, ControllerConfig.validate and MamdaniFis each check the config they
# get, and a live change hands the same object through all three. Not by equality: True
# == 1.0, so an equal config may still be refused.
_CHECKED: collections.deque = collections.deque(maxlen=8)


def check_structure(cfg: FisConfig) -> None:
    """
    Raise :class:`~.errors.FisError` at the first structural fault of ``cfg``.

    Checked in this order: the defuzzifier, the two ranges, input_scale, allow_unstable,
    the input and output sets (names, points, inside their universe), the rules (known
    sets, each input set at most once). Not checked: the stability condition (see
    :meth:`FisConfig.validate`).
    """
    if any(c is cfg for c in _CHECKED):
        return
    if not (isinstance(cfg.defuzzifier, str) and cfg.defuzzifier in DEFUZZIFIERS):
        raise FisError(('defuzzifier',), f'unknown {cfg.defuzzifier!r}; choose one of '
                       + ', '.join(repr(d) for d in DEFUZZIFIERS))
    in_range = _check_range('input_range', cfg.input_range)
    out_range = _check_range('output_range', cfg.output_range)
    scale = cfg.input_scale
    if (not is_real(scale)
            or not math.isfinite(scale) or scale <= 0.0):
        raise FisError(('input_scale',), f'must be a finite number > 0, got {scale!r}')
    if not isinstance(cfg.allow_unstable, bool):
        raise FisError(('allow_unstable',), f'must be a bool, got {cfg.allow_unstable!r}')
    in_names = _check_sets('input', cfg.input_sets, in_range)
    out_names = _check_sets('output', cfg.output_sets, out_range)
    if not isinstance(cfg.rules, tuple) or not cfg.rules:
        raise FisError(('rules',), 'needs at least one (input set, output set) rule, '
                                   f'got {cfg.rules!r}')
    seen = set()
    for k, rule in enumerate(cfg.rules):
        if not (isinstance(rule, tuple) and len(rule) == 2
                and all(isinstance(v, str) for v in rule)):
            raise FisError(('rules', k), f'expected (input set, output set), got {rule!r}')
        a, b = rule
        arrow = f'{a}->{b}'
        if a not in in_names:
            raise FisError(('rules', k), f'no input set {a!r} (have {", ".join(in_names)})',
                           arrow)
        if b not in out_names:
            raise FisError(('rules', k), f'no output set {b!r} (have {", ".join(out_names)})',
                           arrow)
        if a in seen:
            raise FisError(('rules', k), f'input set {a!r} already has a rule', arrow)
        seen.add(a)
    _CHECKED.append(cfg)
