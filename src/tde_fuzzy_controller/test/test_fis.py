"""
Tests of the Mamdani FIS (no ROS): hand-worked values, references, validation.

The comparisons with scikit-fuzzy are in test_fis_vs_skfuzzy.py.
"""

import copy
import math
import re
import warnings

import numpy as np
import pytest

from tde_fuzzy_controller.fuzzy import (FisConfig, FisError, MamdaniFis, membership,
                                        PAPER_INPUT_SETS, PAPER_OUTPUT_SETS, PAPER_RULES,
                                        trapezoid, triangle)
from tde_fuzzy_controller.fuzzy.table import build


def _polygon_centroid(vertices):
    """Centroid of the piecewise-linear function through ``vertices`` [(y, m), ...]."""
    num = den = 0.0
    for (y0, m0), (y1, m1) in zip(vertices[:-1], vertices[1:]):
        den += (y1 - y0) * (m0 + m1) / 2.0
        num += (y1 - y0) * (y0 * (2.0 * m0 + m1) + y1 * (m0 + 2.0 * m1)) / 6.0
    return num / den


# A FIS with a gap in the input coverage: no rule fires for -0.3 < x < 0.1 and x > 0.9.
GAP = FisConfig(input_sets=(('N', (-1.0, -0.6, -0.3)), ('P', (0.1, 0.5, 0.9))),
                output_sets=(('N', (-1.0, -0.5, 0.0)), ('P', (0.0, 0.4, 0.7))),
                rules=(('N', 'N'), ('P', 'P')), allow_unstable=True)

# Shoulders (vertical edges) on both sides, inputs and outputs.
SHOULDERS = FisConfig(
    input_sets=(('N', (-1.0, -1.0, 0.0)), ('Z', (-0.5, 0.0, 0.5)), ('P', (0.0, 1.0, 1.0))),
    output_sets=(('N', (-1.0, -1.0, -0.5, 0.0)), ('Z', (-0.3, 0.0, 0.3)),
                 ('P', (0.0, 0.5, 1.0, 1.0))),
    rules=(('N', 'N'), ('Z', 'Z'), ('P', 'P')))

# Not mirror-symmetric, with jumps in the input sets inside the universe.
ASYMMETRIC = FisConfig(
    input_sets=(('A', (-1.0, -0.5, -0.2, -0.2)), ('B', (-0.3, 0.0, 0.3)),
                ('C', (0.2, 0.2, 0.5, 1.0))),
    output_sets=(('X', (-1.0, -0.7, -0.2)), ('Y', (-0.3, 0.05, 0.3)),
                 ('Z', (0.1, 0.2, 0.2, 0.9))),
    rules=(('A', 'X'), ('B', 'Y'), ('C', 'Z')), allow_unstable=True)


# --------------------------------------------------------------------------------------
# Membership functions
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize('x, expected', [
    (-0.7, 0.0), (-0.65, 0.0), (-0.44, 0.5), (-0.23, 1.0), (-0.17, 0.5), (-0.11, 0.0),
    (0.0, 0.0)], ids=lambda v: str(v))
def test_triangle_nm_by_hand(x, expected):
    # NM = f(x; -0.65, -0.23, -0.11): midpoints -0.44 of [a, b] and -0.17 of [b, c]
    assert triangle(x, -0.65, -0.23, -0.11) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize('x, expected', [
    (-2.0, 0.0), (-1.5, 0.0), (-1.25, 0.5), (-1.0, 1.0), (-0.8, 1.0), (-0.6, 1.0),
    (-0.45, 0.5), (-0.3, 0.0), (0.5, 0.0)], ids=lambda v: str(v))
def test_trapezoid_nb_by_hand(x, expected):
    # NB = f(x; -1.5, -1, -0.6, -0.3)
    assert trapezoid(x, -1.5, -1.0, -0.6, -0.3) == pytest.approx(expected, abs=1e-15)


def test_vertices_are_exact():
    assert triangle(-0.23, -0.65, -0.23, -0.11) == 1.0
    assert triangle(0.1, 0.0, 0.1, 0.285) == 1.0
    assert trapezoid(0.6, 0.3, 0.6, 1.0, 1.5) == 1.0
    assert trapezoid(0.3, 0.3, 0.6, 1.0, 1.5) == 0.0


def test_shoulders_take_one_at_the_vertical_edge():
    # a == b: vertical left edge; the edge itself belongs to the plateau
    assert triangle(0.0, 0.0, 0.0, 1.0) == 1.0
    assert triangle(-1e-12, 0.0, 0.0, 1.0) == 0.0
    assert triangle(0.25, 0.0, 0.0, 1.0) == 0.75
    # c == d: vertical right edge
    assert trapezoid(1.0, 0.0, 0.5, 1.0, 1.0) == 1.0
    assert trapezoid(1.0 + 1e-12, 0.0, 0.5, 1.0, 1.0) == 0.0
    # both: a crisp interval
    np.testing.assert_array_equal(trapezoid(np.array([-0.1, 0.0, 0.5, 1.0, 1.1]),
                                            0.0, 0.0, 1.0, 1.0), [0, 1, 1, 1, 0])


def test_membership_arrays_nan_and_dispatch():
    x = np.array([[-0.44, -0.23], [np.nan, -0.17]])
    y = membership(x, (-0.65, -0.23, -0.11))
    assert y.shape == (2, 2)
    np.testing.assert_allclose(y[0], [0.5, 1.0])
    assert math.isnan(y[1, 0])
    assert math.isnan(trapezoid(math.nan, 0.0, 0.0, 1.0, 1.0))
    assert membership(-1.25, (-1.5, -1.0, -0.6, -0.3)) == pytest.approx(0.5)
    assert isinstance(triangle(0.0, -1.0, 0.0, 1.0), float)


@pytest.mark.parametrize('points, match', [
    ((0.0, 1.0), '3 \\(triangle\\) or 4'),
    ((0.0, 1.0, 0.5), 'must be ordered'),
    ((0.5, 0.5, 0.5), 'all equal'),
    ((0.0, math.inf, 1.0), 'not finite'),
], ids=['two', 'unordered', 'equal', 'inf'])
def test_membership_rejects_bad_points(points, match):
    with pytest.raises(ValueError, match=match):
        membership(0.0, points)


# --------------------------------------------------------------------------------------
# Configuration and validation
# --------------------------------------------------------------------------------------

def test_paper_config_is_the_papers():
    cfg = FisConfig.paper()
    assert cfg == FisConfig()
    assert dict(cfg.input_sets) == {
        'NB': (-1.5, -1.0, -0.6, -0.3), 'NM': (-0.65, -0.23, -0.11),
        'NS': (-0.285, -0.1, 0.0), 'Zero': (-0.1, 0.0, 0.1), 'PS': (0.0, 0.1, 0.285),
        'PM': (0.11, 0.23, 0.65), 'PB': (0.3, 0.6, 1.0, 1.5)}
    assert dict(cfg.output_sets) == {
        'NB': (-1.5, -1.0, -0.9, -0.6), 'NM': (-0.8, -0.6, -0.3),
        'NS': (-0.6, -0.3, -0.05), 'Zero': (-0.1, 0.0, 0.1), 'PS': (0.05, 0.3, 0.6),
        'PM': (0.3, 0.6, 0.8), 'PB': (0.6, 0.9, 1.0, 1.5)}
    assert [name for name, _ in cfg.input_sets] == ['NB', 'NM', 'NS', 'Zero', 'PS', 'PM', 'PB']
    assert cfg.rules == (('Zero', 'Zero'), ('NB', 'NB'), ('NM', 'NM'), ('NS', 'NS'),
                         ('PB', 'PB'), ('PM', 'PM'), ('PS', 'PS'))
    assert (cfg.input_range, cfg.output_range, cfg.input_scale) == ((-1.0, 1.0), (-1.0, 1.0),
                                                                    1.0)
    assert cfg.defuzzifier == 'centroid' and cfg.allow_unstable is False
    cfg.validate()


def test_config_normalises_lists_to_tuples():
    cfg = FisConfig(input_sets=[[name, list(p)] for name, p in PAPER_INPUT_SETS],
                    output_sets=[(name, list(p)) for name, p in PAPER_OUTPUT_SETS],
                    rules=[list(r) for r in PAPER_RULES], input_range=[-1, 1],
                    output_range=[-1.0, 1.0], input_scale=1)
    assert cfg == FisConfig.paper()
    assert hash(cfg) == hash(FisConfig.paper())


def _with_input(name, points):
    return tuple((n, points if n == name else p) for n, p in PAPER_INPUT_SETS)


@pytest.mark.parametrize('changes, match', [
    (dict(input_sets=_with_input('NM', (-0.65, -0.23))), "input set 'NM'.*3 \\(triangle\\)"),
    (dict(input_sets=_with_input('NM', (-0.65, -0.23, -0.1, 0.0, 0.1))), 'got 5'),
    (dict(input_sets=_with_input('NM', (-0.65, math.nan, -0.11))), 'not finite'),
    (dict(input_sets=_with_input('NM', (-0.23, -0.65, -0.11))), "'NM'.*must be ordered"),
    (dict(input_sets=_with_input('NM', (-0.2, -0.2, -0.2))), 'all equal'),
    (dict(input_sets=_with_input('NM', ('a', 'b', 'c'))), 'is not a number'),
    (dict(input_sets=_with_input('NM', (1.5, 2.0, 3.0))), 'lie outside input_range'),
    (dict(input_range=(1.0, -1.0)), 'input_range: must be ordered'),
    (dict(output_range=(-1.0, math.inf)), 'output_range'),
    (dict(input_scale=0.0), 'input_scale'),
    (dict(input_scale=-2.0), 'input_scale'),
    (dict(input_scale=math.nan), 'input_scale'),
    (dict(input_sets=PAPER_INPUT_SETS + (('NB', (0.0, 0.5, 1.0)),)), "'NB' appears twice"),
    (dict(output_sets=(('', (0.0, 0.5, 1.0)),) + PAPER_OUTPUT_SETS), 'non-empty'),
    (dict(output_sets=(('P-B', (0.0, 0.5, 1.0)),) + PAPER_OUTPUT_SETS), 'must match'),
    (dict(rules=PAPER_RULES + (('XX', 'NB'),)), "no input set 'XX'"),
    (dict(rules=(('NB', 'YY'),)), "no output set 'YY'"),
    (dict(rules=PAPER_RULES + (('NB', 'PB'),)), "input set 'NB' already has a rule"),
    (dict(rules=()), 'at least one'),
    (dict(defuzzifier='centroid_10'), 'unknown'),
    (dict(defuzzifier='Centroid'), 'unknown'),
    (dict(defuzzifier='cent'), 'unknown'),
    (dict(allow_unstable='yes'), 'allow_unstable'),
], ids=lambda v: None if isinstance(v, dict) else v)
def test_validate_rejects_with_a_reason(changes, match):
    cfg = FisConfig.paper(**changes)
    with pytest.raises(ValueError, match=match):
        cfg.validate()
    with pytest.raises(ValueError, match=match):
        MamdaniFis(cfg)


@pytest.mark.parametrize('changes, path, subject, reason', [
    (dict(input_sets=_with_input('Zero', (-0.1, 0.1, 0.0))), ('input', 'Zero'), '',
     r'^points \(-0\.1, 0\.1, 0\.0\): must be ordered'),
    (dict(output_sets=(('P-B', (0.0, 0.5, 1.0)),)), ('output', 'P-B'), '', '^names must'),
    (dict(output_sets=PAPER_OUTPUT_SETS * 2), ('output_sets',), '',
     "^set name 'NB' appears twice$"),
    (dict(rules=PAPER_RULES[:3] + (('NB', 'PB'),)), ('rules', 3), 'NB->PB',
     "^input set 'NB' already has a rule$"),
    (dict(rules=()), ('rules',), '', '^needs at least one'),
    (dict(input_range=(1.0, -1.0)), ('input_range',), '', r'^must be ordered lo < hi'),
    (dict(defuzzifier='cent'), ('defuzzifier',), '', "^unknown 'cent'"),
    (dict(rules=(('Zero', 'Zero'), ('PS', 'NS'), ('NS', 'NS'))), (), '',
     r'^stability condition x \* fuzzy\(x\) > 0 fails'),
], ids=lambda v: None if isinstance(v, dict) else str(v))
def test_validate_raises_a_fis_error_with_the_field_path(changes, path, subject, reason):
    with pytest.raises(FisError) as info:
        FisConfig.paper(**changes).validate()
    error = info.value
    assert (error.path, error.subject) == (path, subject)
    assert re.search(reason, error.reason)
    assert str(error).endswith(error.reason)                  # the message is built from it
    assert isinstance(error, ValueError)


def test_fis_error_messages_name_the_field():
    assert str(FisError(('input', 'Zero'), 'bad')) == "input set 'Zero': bad"
    assert str(FisError(('rules', 3), 'bad', 'NB->PB')) == 'rules[3] NB->PB: bad'
    assert str(FisError(('input_range',), 'bad')) == 'input_range: bad'
    assert str(FisError((), 'bad')) == 'bad'
    assert FisError(('rules', 3), 'bad', 'NB->PB').describe('fis.rules[3]') == \
        'fis.rules[3] NB->PB: bad'
    # the fields survive a copy (args carry them)
    again = copy.copy(FisError(('output', 'PB'), 'bad'))
    assert (again.path, again.reason) == (('output', 'PB'), 'bad')
    assert str(again) == "output set 'PB': bad"


def test_sign_condition_holds_for_the_paper(paper, paper_101):
    FisConfig.paper().validate()
    x = np.linspace(-1.0, 1.0, 200001)
    x = x[np.abs(x) > 1e-12]
    for fis in (paper, paper_101):
        assert np.all(x * fis.evaluate_array(x) > 0.0)
    # and with a margin: fuzzy(x) / x >= 0.86 on the universe, the least at |x| = 1
    assert np.min(paper.evaluate_array(x) / x) == pytest.approx(0.86)


def test_sign_condition_violation_is_rejected_with_the_x():
    # PS -> NS: for small x > 0, Zero and NS fire and the centroid is negative.
    rules = tuple(('PS', 'NS') if r == ('PS', 'PS') else r for r in PAPER_RULES)
    bad = FisConfig.paper(rules=rules)
    # first grid point after 0 (the 20001-point grid has a step of 1e-4)
    with pytest.raises(ValueError, match=r'x \* fuzzy\(x\) > 0 fails at x = 0\.0001 .*'
                                         r'fuzzy\(x\) = -'):
        bad.validate()
    with pytest.raises(ValueError, match='fails at x = 0.0001'):
        MamdaniFis(bad)
    fis = MamdaniFis(FisConfig.paper(rules=rules, allow_unstable=True))
    assert fis.evaluate(0.05) < 0.0
    assert fis.evaluate(-0.05) < 0.0          # negative side unchanged: NS -> NS


def test_a_gap_breaks_the_sign_condition():
    # GAP's N set is 0 at x = -1 already: no rule fires there, fuzzy = 0.
    gap = FisConfig(**{**GAP.__dict__, 'allow_unstable': False})
    with pytest.raises(ValueError, match=r'fails at x = -1 .* fuzzy\(x\) = 0;'):
        gap.validate()
    inner = FisConfig(**{**gap.__dict__, 'input_range': (-0.9, 0.9)})
    with pytest.raises(ValueError, match=r'fails at x = -0\.3 .* fuzzy\(x\) = 0;'):
        inner.validate()


# --------------------------------------------------------------------------------------
# Hand-worked values of the surface
# --------------------------------------------------------------------------------------

def test_fuzzy_zero_is_zero(paper, paper_101):
    assert paper.evaluate(0.0) == 0.0
    assert paper_101.evaluate(0.0) == 0.0
    assert paper.exact_centroid(0.0) == pytest.approx(0.0, abs=1e-15)
    assert paper.discrete_centroid_101(0.0) == pytest.approx(0.0, abs=1e-15)


def test_surface_is_odd(paper, paper_101):
    x = np.concatenate([np.linspace(0.0, 1.2, 120001), paper.breakpoints])
    for fis in (paper, paper_101):
        np.testing.assert_array_equal(fis.evaluate_array(-x), -fis.evaluate_array(x))
        assert fis.evaluate(-0.37) == -fis.evaluate(0.37)
    np.testing.assert_allclose(paper.exact_centroid(-x[::100]), -paper.exact_centroid(x[::100]),
                               rtol=0, atol=1e-14)


def test_only_nb_fires_by_hand(paper, paper_101):
    # For -1 <= x <= -0.65 only NB fires, with w = 1. M is NB's output cut to [-1, 1]:
    # 1 on [-1, -0.9], then (-0.6 - y)/0.3 down to 0 at -0.6.
    #   area   = 0.1 + 0.3/2                                    = 0.25
    #   moment = int_{-1}^{-0.9} y dy + 0.15 * (-0.9 + 0.3/3)   = -0.095 - 0.12 = -0.215
    #   fuzzy  = -0.215 / 0.25                                  = -0.86
    for x in (-1.0, -0.8, -0.65):
        assert paper.exact_centroid(x) == pytest.approx(-0.86, abs=1e-15)
        assert paper.evaluate(x) == pytest.approx(-0.86, abs=1e-15)
    assert paper.evaluate(-7.0) == pytest.approx(-0.86, abs=1e-15)        # clipped
    # MATLAB's 101 samples y_k = -1 + 0.02 k: 6 ones on [-1, -0.9], then (15 - i)/15 at
    # y = -0.9 + 0.02 i, i = 1..14.  sum M = 6 + 105/15 = 13;
    # sum y M = (-6 + 0.02 * 15) + (-0.9 * 7 + 0.02 * 560 / 15) = -168.8 / 15
    assert paper_101.discrete_centroid_101(-0.8) == pytest.approx(-168.8 / 195, abs=1e-15)
    assert paper_101.evaluate(-0.8) == pytest.approx(-168.8 / 195, abs=1e-15)


def test_only_ps_fires_by_hand(paper):
    # On [0.1, 0.11] only PS fires (Zero ends at 0.1, PM starts at 0.11), w = (0.285-x)/0.185.
    # x = 0.1: w = 1, the whole triangle (0.05, 0.3, 0.6): centroid (a + b + c)/3.
    assert paper.exact_centroid(0.1) == pytest.approx(0.95 / 3, abs=1e-15)
    assert paper.evaluate(0.1) == pytest.approx(0.95 / 3, abs=1e-15)
    # x = 0.105: w = h = 0.18/0.185 = 36/37. Clipping at h removes the top triangle
    # (a', h), (b, 1), (c', h) with a' = a + h (b - a), c' = c - h (c - b): its area is
    # (1 - h)^2 times the whole one's, its centroid (a' + b + c')/3. So
    #   fuzzy = (g - (1 - h)^2 g_top) / (1 - (1 - h)^2),  g = (a + b + c)/3.
    a, b, c, h = 0.05, 0.3, 0.6, 36.0 / 37.0
    g, g_top = (a + b + c) / 3, (a + h * (b - a) + b + c - h * (c - b)) / 3
    expected = (g - (1 - h) ** 2 * g_top) / (1 - (1 - h) ** 2)
    assert expected == pytest.approx(0.316679, abs=1e-6)
    assert paper.exact_centroid(0.105) == pytest.approx(expected, abs=1e-14)
    assert paper.evaluate(0.105) == pytest.approx(expected, abs=1e-14)


def test_two_rules_by_hand(paper):
    # x = 0.05: Zero and PS fire at 0.5 each. M rises on Zero's left edge to 0.5 at -0.05,
    # is flat to 0.05, follows Zero's falling edge (0.1 - y)/0.1 down to where PS's rising
    # edge (y - 0.05)/0.25 crosses it (14 y = 1.2: y = 0.6/7, height 1/7), rises with PS
    # to 0.5 at 0.175, is flat to 0.45 and falls to 0 at 0.6.
    m = [(-0.1, 0.0), (-0.05, 0.5), (0.05, 0.5), (0.6 / 7, 1 / 7), (0.175, 0.5),
         (0.45, 0.5), (0.6, 0.0)]
    assert paper.exact_centroid(0.05) == pytest.approx(_polygon_centroid(m), abs=1e-14)
    assert paper.evaluate(0.05) == pytest.approx(_polygon_centroid(m), abs=1e-14)
    # x = 0.09: Zero at 0.1, PS at 0.9. Zero's clip level 0.1 meets PS's rising edge at
    # y = 0.05 + 0.1 * 0.25 = 0.075 -- a kink that moves with x.
    m = [(-0.1, 0.0), (-0.09, 0.1), (0.075, 0.1), (0.275, 0.9), (0.33, 0.9), (0.6, 0.0)]
    assert paper.exact_centroid(0.09) == pytest.approx(_polygon_centroid(m), abs=1e-14)
    assert paper.evaluate(0.09) == pytest.approx(_polygon_centroid(m), abs=1e-14)


def test_slope_at_zero_by_hand(paper):
    # Near 0+: Zero clipped at 1 - 10x (area 0.1 to first order, centroid 0) and a strip of
    # PS of height 10x visible on [0.1, 0.6] (under Zero below 0.1): moment 10x*0.5*0.35.
    # fuzzy ~ 1.75 x / 0.1 = 17.5 x.
    assert paper.evaluate(1e-7) / 1e-7 == pytest.approx(17.5, rel=1e-5)


def test_surface_kinks_and_dip(paper):
    # Only PM fires on [0.285, 0.3]; clipping PM's asymmetric output triangle (0.3, 0.6,
    # 0.8) moves its centroid toward the middle of the base, 0.55: the surface dips.
    assert paper.evaluate(0.3) < paper.evaluate(0.285)
    assert paper.evaluate(0.285) - paper.evaluate(0.3) == pytest.approx(2.88e-4, abs=1e-6)
    # saturation: for x >= 0.65 only PB fires with w = 1
    assert paper.evaluate(0.65) == pytest.approx(0.86, abs=1e-15)
    assert paper.evaluate(0.9) == pytest.approx(0.86, abs=1e-15)


# --------------------------------------------------------------------------------------
# Fast path against the references
# --------------------------------------------------------------------------------------

def _dense(fis, n=200001):
    lo, hi = (v * fis.config.input_scale for v in fis.config.input_range)
    b = fis.breakpoints * fis.config.input_scale
    return np.concatenate([np.linspace(lo - 0.1, hi + 0.1, n), b, -b, b + 1e-12, b - 1e-12,
                           b + 1e-9, b - 1e-9])


@pytest.mark.parametrize('cfg', [FisConfig.paper(), FisConfig.paper(input_scale=0.05),
                                 SHOULDERS, ASYMMETRIC, GAP],
                         ids=['paper', 'scaled', 'shoulders', 'asymmetric', 'gap'])
@pytest.mark.parametrize('defuzzifier', ['centroid', 'centroid_101'])
def test_fast_path_matches_reference_densely(cfg, defuzzifier):
    fis = MamdaniFis(FisConfig(**{**cfg.__dict__, 'defuzzifier': defuzzifier}))
    x = _dense(fis)
    ref = (fis.exact_centroid(x) if defuzzifier == 'centroid'
           else fis.discrete_centroid_101(x))
    assert np.max(np.abs(fis.evaluate_array(x) - ref)) <= 1e-9
    # the scalar loop of the control path, 3 joints at a time, and the scalar call
    sub, out = x[::37], np.empty(3)
    got = np.concatenate([fis.evaluate_into(sub[i:i + 3], out).copy()[:sub[i:i + 3].size]
                          for i in range(0, sub.size, 3)])
    assert np.max(np.abs(got - ref[::37])) <= 1e-9
    assert max(abs(fis.evaluate(v) - r) for v, r in zip(sub[::50], ref[::37][::50])) <= 1e-9


def test_exact_centroid_against_brute_force_integration(paper):
    # Independent of the kink bookkeeping: trapezoidal rule on 2e6 + 1 samples of M(y).
    # For piecewise-linear M its error is below h^2 * (sum of slope jumps) ~ 1e-11.
    y = np.linspace(-1.0, 1.0, 2000001)
    out = dict(PAPER_OUTPUT_SETS)
    for x in (-0.7, -0.42, -0.2, -0.105, 0.03, 0.09, 0.2, 0.29, 0.47):
        w = paper.firing_strengths(x)
        m = np.zeros_like(y)
        for wr, (_, b) in zip(w, PAPER_RULES):
            m = np.maximum(m, np.minimum(wr, membership(y, out[b])))
        brute = np.trapezoid(m * y, y) / np.trapezoid(m, y)
        assert paper.exact_centroid(x) == pytest.approx(brute, abs=1e-9)


def test_centroid_101_is_the_direct_101_point_sum(paper, paper_101):
    y = np.linspace(-1.0, 1.0, 101)
    ins, outs = dict(PAPER_INPUT_SETS), dict(PAPER_OUTPUT_SETS)
    xs = np.linspace(-1.0, 1.0, 2001)
    direct = []
    for x in xs:
        m = np.zeros(101)
        for a, b in PAPER_RULES:
            m = np.maximum(m, np.minimum(membership(x, ins[a]), membership(y, outs[b])))
        direct.append(np.sum(y * m) / np.sum(m))
    np.testing.assert_allclose(paper_101.evaluate_array(xs), direct, rtol=0, atol=1e-12)
    np.testing.assert_allclose(paper.discrete_centroid_101(xs), direct, rtol=0, atol=1e-12)
    # the two centroids differ by up to ~7e-3 on the paper's FIS
    gap = np.max(np.abs(paper.evaluate_array(xs) - paper_101.evaluate_array(xs)))
    assert 1e-3 < gap < 1e-2


def test_evaluators_agree_and_handle_edges(paper):
    s = np.array([0.0123, -0.271, 0.64])
    out = np.full(3, np.nan)
    assert paper.evaluate_into(s, out) is out
    np.testing.assert_array_equal(out, [paper.evaluate(v) for v in s])
    np.testing.assert_array_equal(out, paper.evaluate_array(s))
    big = np.linspace(-1.5, 1.5, 1001)                     # the numpy branch
    big_out = np.empty_like(big)
    paper.evaluate_into(big, big_out)
    np.testing.assert_array_equal(big_out, [paper.evaluate(v) for v in big])
    assert math.isnan(paper.evaluate(math.nan))
    assert paper.evaluate(math.inf) == paper.evaluate(1.0)
    assert paper.evaluate(-math.inf) == paper.evaluate(-1.0)
    edge = np.array([math.nan, 2.0, -0.0])
    paper.evaluate_into(edge, out)
    assert math.isnan(out[0]) and out[1] == paper.evaluate(1.0) and out[2] == 0.0


def test_input_scale_divides_the_input(paper):
    scaled = MamdaniFis(FisConfig.paper(input_scale=0.05))
    for s in (-0.06, -0.01, 0.004, 0.02, 0.049):
        assert scaled.evaluate(s) == pytest.approx(paper.evaluate(s / 0.05), abs=1e-15)
    assert scaled.evaluate(0.2) == paper.evaluate(1.0)                # clipped at 0.05


def test_firing_strengths(paper):
    w = paper.firing_strengths(0.05)
    # rules: Zero, NB, NM, NS, PB, PM, PS
    np.testing.assert_allclose(w, [0.5, 0, 0, 0, 0, 0, 0.5], atol=1e-15)
    assert paper.firing_strengths(np.zeros((2, 3))).shape == (2, 3, 7)


def test_no_rule_fires_gives_zero():
    fis = MamdaniFis(GAP)
    fis_101 = MamdaniFis(FisConfig(**{**GAP.__dict__, 'defuzzifier': 'centroid_101'}))
    x = np.array([-0.3, -0.2, 0.0, 0.05, 0.1, 0.95, 1.0])
    with warnings.catch_warnings(), np.errstate(all='raise'):
        warnings.simplefilter('error')
        for f in (fis, fis_101):
            assert np.all(f.firing_strengths(x) == 0.0)
            np.testing.assert_array_equal(f.evaluate_array(x), 0.0)
            assert [f.evaluate(v) for v in x] == [0.0] * x.size
            np.testing.assert_array_equal(f.evaluate_into(x, np.empty(x.size)), 0.0)
        np.testing.assert_array_equal(fis.exact_centroid(x), 0.0)
        np.testing.assert_array_equal(fis.discrete_centroid_101(x), 0.0)
    # next to the gap the limit is the centroid of the thin clipped set, not 0
    assert fis.evaluate(0.1 + 1e-12) == pytest.approx(fis.exact_centroid(0.1 + 1e-12),
                                                      abs=1e-9)
    assert fis.evaluate(0.1 + 1e-12) > 0.3


def test_zero_area_on_the_101_samples_gives_zero():
    # Output set T lies between the samples 0 and 0.02: firing it alone, the 101-point
    # sum is zero (the exact centroid is its peak, 0.005).
    cfg = FisConfig(input_sets=(('N', (-1.0, -1.0, 0.0)), ('P', (0.0, 1.0, 1.0))),
                    output_sets=(('N', (-1.0, -0.5, 0.0)), ('T', (0.001, 0.005, 0.009))),
                    rules=(('N', 'N'), ('P', 'T')), defuzzifier='centroid_101')
    fis = MamdaniFis(FisConfig(**{**cfg.__dict__, 'allow_unstable': True}))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert fis.evaluate(0.5) == 0.0
        assert fis.discrete_centroid_101(0.5) == 0.0
    assert fis.exact_centroid(0.5) == pytest.approx(0.005, abs=1e-15)
    with pytest.raises(ValueError, match='fails at x = 0.0001'):
        cfg.validate()


def test_validate_then_build_builds_once():
    cfg = FisConfig.paper(input_scale=0.5)
    build.cache_clear()
    cfg.validate()
    MamdaniFis(cfg)
    MamdaniFis(FisConfig.paper(input_scale=0.5))          # equal by value: the same entry
    assert (build.cache_info().misses, build.cache_info().hits) == (1, 2)


def test_build_reports_its_table(paper):
    assert paper.fit_error <= 1e-12
    assert 0 < paper.n_segments < 1000
    b = paper.breakpoints
    assert b[0] == 0.0 and b[-1] == 1.0                   # odd FIS: tabulated on [0, 1]
    for kink in (0.0, 0.1, 0.11, 0.285, 0.3, 0.6, 0.65):  # input vertices
        assert np.any(np.isclose(b, kink, rtol=0, atol=1e-15))
