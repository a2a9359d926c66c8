"""
The FIS against scikit-fuzzy, the reference implementation (installed by requirements.txt).

Apart from test_fis.py so that the other FIS tests collect and run without scikit-fuzzy.
"""

import numpy as np
import pytest
import skfuzzy
from skfuzzy import control as skctrl

from tde_fuzzy_controller.fuzzy import PAPER_INPUT_SETS, PAPER_OUTPUT_SETS, PAPER_RULES


# What skfuzzy.control computes (0.5.0): each antecedent membership by np.interp on the
# antecedent's universe; each consequent term clipped at its activation (min) after
# inserting into the universe the points where the *sampled* term crosses its own level;
# max over terms; then defuzz 'centroid', which integrates the piecewise-linear
# interpolant of those samples exactly (trapezoids with exact first moments). So it is
# exact when the universes contain every kink. Its inputs contain all input vertices
# here; the output universe misses only the points where one term's clip level meets
# another term's edge.

# skfuzzy 0.5.0 calls np.maximum with a positional out argument; not ours to fix.
_sk_warning = pytest.mark.filterwarnings('ignore:Passing more than 2:DeprecationWarning')


def _sk_simulation(out_universe):
    in_universe = np.union1d(np.linspace(-1.0, 1.0, 2001),
                             [v for _, p in PAPER_INPUT_SETS for v in p if -1 <= v <= 1])
    s = skctrl.Antecedent(in_universe, 's')
    u = skctrl.Consequent(out_universe, 'u', defuzzify_method='centroid')
    for var, sets in ((s, PAPER_INPUT_SETS), (u, PAPER_OUTPUT_SETS)):
        for name, p in sets:
            f = skfuzzy.trimf if len(p) == 3 else skfuzzy.trapmf
            var[name] = f(var.universe, list(p))
    system = skctrl.ControlSystem([skctrl.Rule(s[a], u[b]) for a, b in PAPER_RULES])
    return skctrl.ControlSystemSimulation(system, cache=False), in_universe


def _edges():
    edges = []                                       # (base, slope): y = base + h slope
    for _, p in PAPER_OUTPUT_SETS:
        a, b, c, d = (p[0], p[1], p[1], p[2]) if len(p) == 3 else p
        edges += [(a, b - a)] if b > a else []
        edges += [(d, c - d)] if d > c else []
    return edges


def _fixed_kinks():
    pts = [v for _, p in PAPER_OUTPUT_SETS for v in p if -1.0 <= v <= 1.0]
    edges = _edges()
    for i, (b1, s1) in enumerate(edges):
        for b2, s2 in edges[i + 1:]:
            if s1 != s2 and 0.0 < (b2 - b1) / (s1 - s2) < 1.0:
                pts.append(b1 + (b2 - b1) / (s1 - s2) * s1)
    return [p for p in pts if -1.0 <= p <= 1.0]


def _sk(sim, x):
    sim.input['s'] = x
    sim.compute()
    return sim.output['u']


@_sk_warning
def test_skfuzzy_fine_universe_agrees_within_the_missing_kink_bound(paper):
    h = 1e-4
    sim, _ = _sk_simulation(np.union1d(np.linspace(-1.0, 1.0, 20001), _fixed_kinks()))
    # Bound: a missing kink where a flat clip level meets an edge of slope <= 10 (Zero's)
    # inside one grid cell adds a sliver of area <= h^2 * 10 / 8 to int M and (|y| <= 1)
    # to int y M; at most 2 terms fire here, so <= 4 such kinks. With int M >= 0.1 (the
    # smallest area, at x = 0) the centroid is off by <= 2 * 4 * 1.25e-8 / 0.1 = 1e-6.
    tol = 2 * 4 * h ** 2 * 10 / 8 / 0.1
    x = np.linspace(-1.0, 1.0, 81)
    got = np.array([_sk(sim, v) for v in x])
    assert np.max(np.abs(got - paper.exact_centroid(x))) <= tol


@_sk_warning
def test_skfuzzy_agrees_exactly_with_every_kink_in_the_universe(paper):
    # Per x, add the moving kinks: where each activation level meets each output edge.
    sim0, in_universe = _sk_simulation(np.linspace(-1.0, 1.0, 101))
    ins = dict(PAPER_INPUT_SETS)
    for x in np.linspace(-0.98, 0.98, 29):
        mfs = {n: (skfuzzy.trimf if len(p) == 3 else skfuzzy.trapmf)(in_universe, list(p))
               for n, p in ins.items()}
        levels = [skfuzzy.interp_membership(in_universe, mfs[a], x) for a, _ in PAPER_RULES]
        moving = [b + w * s for w in levels for b, s in _edges()]
        universe = np.union1d(np.linspace(-1.0, 1.0, 101),
                              [p for p in _fixed_kinks() + moving if -1.0 <= p <= 1.0])
        sim, _ = _sk_simulation(universe)
        assert _sk(sim, x) == pytest.approx(paper.exact_centroid(x), abs=1e-12)


@_sk_warning
def test_skfuzzy_defuzz_reproduces_centroid_101_on_padded_samples(paper_101):
    # No skfuzzy.control setting gives the plain sum: the control API always inserts the
    # clip points into the universe. But defuzz(y, M, 'centroid') on a uniform grid gives
    # every inner sample the weight h, exactly like sum(y M)/sum(M); only the two end
    # samples get less. Padding one zero sample at each end makes it the discrete sum.
    y = np.linspace(-1.0, 1.0, 101)
    y_pad = np.concatenate([[-1.02], y, [1.02]])
    in_universe = np.linspace(-1.0, 1.0, 2001)
    ins, outs = dict(PAPER_INPUT_SETS), dict(PAPER_OUTPUT_SETS)
    shape = {3: skfuzzy.trimf, 4: skfuzzy.trapmf}
    for x in np.linspace(-1.0, 1.0, 57):
        m = np.zeros(101)
        for a, b in PAPER_RULES:
            w = skfuzzy.interp_membership(in_universe, shape[len(ins[a])](in_universe,
                                                                          list(ins[a])), x)
            m = np.fmax(m, np.fmin(w, shape[len(outs[b])](y, list(outs[b]))))
        got = skfuzzy.defuzz(y_pad, np.concatenate([[0.0], m, [0.0]]), 'centroid')
        assert got == pytest.approx(paper_101.evaluate(x), abs=1e-12)
