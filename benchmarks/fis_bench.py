#!/usr/bin/env python3
"""
Benchmark of the FIS compensator: printed and written as JSON, never asserted.

Side by side, on the paper's FIS, in one run:
  1. MamdaniFis with the exact centroid and with MATLAB's 101-point centroid: build time,
     table size, us per 3-joint ``evaluate_into`` and per scalar ``evaluate``, and the
     largest deviation from its own slow reference on a dense grid (default 1e6 points
     plus every breakpoint and its neighbours), and from the exact centroid;
  2. scikit-fuzzy's control API on the same sets and rules (ControlSystemSimulation,
     one compute per joint, 3 per evaluation) with a 101-point output universe and with
     a fine one (20001 points plus the sets' vertices and crossings), and its deviation
     from the exact centroid on a coarser grid (it is ~10^4 times slower);
  3. the slow exact reference itself, per scalar call.

Run with tools/ws_env.sh python benchmarks/fis_bench.py [--grid N] [--out FILE].
"""

import argparse
import json
import os
import platform
import time
import timeit

import numpy as np
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from tde_fuzzy_controller.fuzzy import FisConfig, MamdaniFis
from tde_fuzzy_controller.fuzzy import table

S3 = np.array([0.0123, -0.271, 0.64])       # one 3-joint input (inside three segments)


def _best_us(fn, number, repeat=7):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def _dense_grid(fis, n):
    lo, hi = fis.config.input_range
    b = fis.breakpoints
    return np.concatenate([np.linspace(lo, hi, n), b, b - 1e-12, b + 1e-12, b - 1e-9,
                           b + 1e-9, -b, -b + 1e-12, -b - 1e-12])


def bench_ours(grid_n):
    rows = {}
    exact_fis = MamdaniFis(FisConfig.paper())
    for name in ('centroid', 'centroid_101'):
        table.build.cache_clear()              # time a real build, not a cache hit
        t0 = time.perf_counter()
        fis = MamdaniFis(FisConfig.paper(defuzzifier=name))
        build = time.perf_counter() - t0
        x = _dense_grid(fis, grid_n)
        t0 = time.perf_counter()
        own_ref = (fis.exact_centroid(x) if name == 'centroid'
                   else fis.discrete_centroid_101(x))
        ref_s = time.perf_counter() - t0
        exact = own_ref if name == 'centroid' else exact_fis.exact_centroid(x)
        fast = fis.evaluate_array(x)
        # The scalar loop (the control path) on a subsample, compared one by one.
        sub = x[::max(1, x.size // 200000)]
        out = np.empty(sub.size)
        for i in range(0, sub.size, 3):
            fis.evaluate_into(sub[i:i + 3], out[i:i + 3])
        own_sub = own_ref[::max(1, x.size // 200000)]
        out3 = np.empty(3)
        rows[name] = {
            'build_ms': build * 1e3,
            'segments': fis.n_segments,
            'us_per_3_joints': _best_us(lambda: fis.evaluate_into(S3, out3), 100000),
            'us_per_scalar': _best_us(lambda: fis.evaluate(0.0123), 100000),
            'grid_points': int(x.size),
            'max_dev_from_own_reference': float(np.max(np.abs(fast - own_ref))),
            'max_dev_scalar_loop': float(np.max(np.abs(out - own_sub))),
            'max_dev_from_exact_centroid': float(np.max(np.abs(fast - exact))),
            'reference_s_for_grid': ref_s,
        }
    return rows, exact_fis


def _skfuzzy_sim(config, out_universe):
    lo, hi = config.input_range
    in_universe = np.union1d(np.linspace(lo, hi, 2001),
                             [v for _, p in config.input_sets for v in p if lo <= v <= hi])
    s = ctrl.Antecedent(in_universe, 's')
    u = ctrl.Consequent(out_universe, 'u', defuzzify_method='centroid')
    for var, sets in ((s, config.input_sets), (u, config.output_sets)):
        for name, p in sets:
            mf = fuzz.trimf if len(p) == 3 else fuzz.trapmf
            var[name] = mf(var.universe, list(p))
    rules = [ctrl.Rule(s[a], u[b]) for a, b in config.rules]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


def _fine_universe(config, n):
    ylo, yhi = config.output_range
    pts = [v for _, p in config.output_sets for v in p if ylo <= v <= yhi]
    # edge-edge crossings, so that only the moving clip/edge kinks are missing
    edges = []
    for _, p in config.output_sets:
        a, b, c, d = (p[0], p[1], p[1], p[2]) if len(p) == 3 else p
        if b > a:
            edges.append((a, b - a))
        if d > c:
            edges.append((d, c - d))
    for i, (b1, s1) in enumerate(edges):
        for b2, s2 in edges[i + 1:]:
            if s1 != s2:
                h = (b2 - b1) / (s1 - s2)
                if 0.0 < h < 1.0 and ylo < b1 + h * s1 < yhi:
                    pts.append(b1 + h * s1)
    return np.union1d(np.linspace(ylo, yhi, n), pts)


def bench_skfuzzy(exact_fis, grid_n):
    config = FisConfig.paper()
    ylo, yhi = config.output_range
    rows = {}
    for label, universe in (('skfuzzy_101', np.linspace(ylo, yhi, 101)),
                            ('skfuzzy_fine', _fine_universe(config, 20001))):
        sim = _skfuzzy_sim(config, universe)

        def three():
            for v in S3.tolist():
                sim.input['s'] = v
                sim.compute()
                sim.output['u']

        number = 200 if universe.size < 1000 else 5
        x = np.linspace(-1.0, 1.0, grid_n)
        t0 = time.perf_counter()
        got = np.empty(x.size)
        for i, v in enumerate(x.tolist()):
            sim.input['s'] = v
            sim.compute()
            got[i] = sim.output['u']
        grid_s = time.perf_counter() - t0
        exact = exact_fis.exact_centroid(x)
        rows[label] = {
            'universe_points': int(universe.size),
            'us_per_3_joints': _best_us(three, number, repeat=5),
            'grid_points': int(x.size),
            'max_dev_from_exact_centroid': float(np.max(np.abs(got - exact))),
            'max_dev_from_centroid_101': float(np.max(np.abs(
                got - exact_fis.discrete_centroid_101(x)))),
            'grid_s': grid_s,
        }
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--grid', type=int, default=1000001,
                        help='grid points for our deviation (default 1000001)')
    parser.add_argument('--sk-grid', type=int, default=401,
                        help='grid points for scikit-fuzzy (default 401)')
    parser.add_argument('--out', default=os.path.join('results', 'bench', 'fis.json'))
    args = parser.parse_args()

    ours, exact_fis = bench_ours(args.grid)
    sk = bench_skfuzzy(exact_fis, args.sk_grid)
    ref_us = _best_us(lambda: exact_fis.exact_centroid(0.0123), 200, repeat=5)

    print(f'{"evaluator":<28}{"us/3 joints":>12}{"us/scalar":>11}{"grid":>9}'
          f'{"max |dev| own ref":>19}{"max |dev| exact":>17}')
    for name, r in ours.items():
        print(f'{"MamdaniFis " + name:<28}{r["us_per_3_joints"]:>12.2f}'
              f'{r["us_per_scalar"]:>11.2f}{r["grid_points"]:>9d}'
              f'{r["max_dev_from_own_reference"]:>19.2e}'
              f'{r["max_dev_from_exact_centroid"]:>17.2e}')
    for name, r in sk.items():
        print(f'{name + " (" + str(r["universe_points"]) + " pts)":<28}'
              f'{r["us_per_3_joints"]:>12.1f}{"":>11}{r["grid_points"]:>9d}'
              f'{"":>19}{r["max_dev_from_exact_centroid"]:>17.2e}')
    print(f'exact reference, one scalar call: {ref_us:.1f} us')
    for name, r in ours.items():
        print(f'{name}: build {r["build_ms"]:.1f} ms, {r["segments"]} segments, '
              f'scalar-loop deviation {r["max_dev_scalar_loop"]:.2e}')

    result = {
        'machine': {'node': platform.node(), 'cores': os.cpu_count(),
                    'python': platform.python_version(), 'numpy': np.__version__,
                    'skfuzzy': fuzz.__version__},
        'input_3_joints': S3.tolist(),
        'mamdani_fis': ours,
        'skfuzzy_control': sk,
        'exact_reference_us_per_scalar': ref_us,
    }
    os.makedirs(os.path.dirname(args.out) or '.', exist_ok=True)
    with open(args.out, 'w') as f:
        json.dump(result, f, indent=2)
    print(f'wrote {args.out}')


if __name__ == '__main__':
    main()
