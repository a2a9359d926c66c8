#!/usr/bin/env python3
"""
The README's tuning figures and tables, by the ``tune`` executable: printed and drawn.

The AT2's default scenario (3 kg payload, friction on, the paper's 20 s protocol, the
paper's law at rest), each sweep a grid search of ``tune`` (saturation allowed, so that
only divergence stops a trial; the tables say where torques saturated):

- K sweeps: K = scale x the paper's diag(10, 15, 20), scale 0.25 to 8 in steps of sqrt(2),
  for TDE-Fuzzy, TDE-TSM and TDE-IVF with 17.5 x K (a linear compensator of the FIS's slope
  at s = 0): docs/tune_k_sweep.png, accuracy (max error, worst joint) against chattering
  (torque TV summed over the joints), the paper's K marked on each curve.
- The fuzzy input scale: TDE-Fuzzy at fis.input_scale 1, 0.1, 0.03, 0.01 for K scales 0.25
  to 4, each beside TDE-IVF of the same slope at s = 0 (17.5 K / input_scale):
  docs/tune_fuzzy_scale.png, and the largest |s| / input_scale (where on its input
  universe the FIS works: the outer sets begin at 0.11 / 0.3).
- The M-bar window: M-bar = scale x the paper's, scale 0.25 to 4, for TDC, TDE-TSM and
  TDE-Fuzzy (the paper's K): max error, TV, ||I - M^-1 Mbar|| and saturation per scale.

``--robot kuka_iiwa`` (or ``panda``) runs the K sweeps and the M-bar window on that preset
(K and M-bar as scales of its controller YAML's): docs/tune_k_sweep_<robot>.png and its
tables.

Run with ``tools/ws_env.sh python benchmarks/tune_sweeps.py [--workers N] [--robot NAME]``
after a build (on the AT2 about 2.5 min of one core per 100 trials, on the iiwa about 6 times
that); the trials go to results/tune-sweeps/[ROBOT/]NAME/ (a second run resumes them: only
new trials run), the figures to docs/.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import sys

import numpy as np

from tde_experiments.tuning.cli import main as tune

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, 'results', 'tune-sweeps')
DOCS = os.path.join(ROOT, 'docs')
#: Slope of the paper's FIS at s = 0 (fuzzy(x) ~ 17.5 x near zero).
FIS_SLOPE = 17.5
K_SCALES = [2.0 ** (i / 2) for i in range(-4, 7)]        # 0.25 ... 8
SCALE_K = [0.25, 0.5, 1.0, 2.0, 4.0]
INPUT_SCALES = [1.0, 0.1, 0.03, 0.01]
M_SCALES = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 4.0]


def _values(name: str, values) -> list[str]:
    return ['--values', f'{name}=' + ','.join(repr(float(v)) for v in values)]


def sweeps(robot: str = 'at2') -> dict[str, list[str]]:
    """Return ``{name: tune arguments}`` of every sweep (on a preset: the K and M-bar ones)."""
    out = {
        'k_tde_fuzzy': ['--law', 'tde_fuzzy'] + _values('k_scale', K_SCALES),
        'k_tde_tsm': ['--law', 'tde_tsm'] + _values('k_scale', K_SCALES),
        'k_tde_ivf_slope': ['--law', 'tde_ivf'] + _values(
            'k_scale', [FIS_SLOPE * k for k in K_SCALES]),
        'scale_tde_fuzzy': ['--law', 'tde_fuzzy'] + _values('fis.input_scale', INPUT_SCALES) +
        _values('k_scale', SCALE_K),
        'scale_tde_ivf_slope': ['--law', 'tde_ivf'] + _values(
            'k_scale', sorted({FIS_SLOPE * k / s for s in INPUT_SCALES[1:] for k in SCALE_K})),
    }
    for law in ('tdc', 'tde_tsm', 'tde_fuzzy'):
        out[f'mbar_{law}'] = ['--law', law] + _values('m_bar_scale', M_SCALES)
    if robot != 'at2':   # the input-scale study is the AT2's
        out = {k: v + ['--robot', robot] for k, v in out.items() if not k.startswith('scale_')}
    return out


def run(name: str, args: list[str], workers: int, robot: str = 'at2') -> list[dict]:
    """Run (or resume) one sweep; return its rows, typed, ordered by trial."""
    out = os.path.join(OUT, name) if robot == 'at2' else os.path.join(OUT, robot, name)
    argv = args + ['--search', 'grid', '--allow-saturation', '--workers', str(workers),
                   '--out', out]
    if os.path.exists(os.path.join(out, 'trials.csv')):
        argv.append('--resume')
    code = tune(argv)
    if code == 2:   # another search in the folder (the sweep changed): start it again
        shutil.rmtree(out)
        code = tune(argv[:-1] if argv[-1] == '--resume' else argv)
    if code not in (0, 1):
        raise SystemExit(f'tune {name}: exit code {code}')
    with open(os.path.join(out, 'trials.csv'), newline='') as f:
        rows = list(csv.DictReader(f))
    typed = []
    for r in rows:
        typed.append({k: (v if k in ('stopped', 'why', 'feasible') else float(v))
                      for k, v in r.items()})
    return sorted(typed, key=lambda r: r['trial'])


def _done(rows: list[dict]) -> list[dict]:
    return [r for r in rows if not r['stopped']]


def _figure():
    """Return a new figure and its axes (matplotlib without a display)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt.subplots(figsize=(7.5, 5.0))


def _save(fig, ax, name: str, title: str, legend_size: int) -> str:
    """Finish a figure of accuracy against chattering, write docs/NAME; return its path."""
    import matplotlib.pyplot as plt
    ax.set_xscale('log')
    ax.set_yscale('log')
    ax.set_xlabel('chattering: torque total variation over 20 s, sum of the joints [N m]')
    ax.set_ylabel('max tracking error, worst joint [deg]')
    ax.set_title(title, fontsize=10)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=legend_size)
    fig.tight_layout()
    path = os.path.join(DOCS, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_k_sweep(results: dict, robot: str = 'at2') -> str:
    """Draw the K sweeps; return the figure's path."""
    fig, ax = _figure()
    curves = (('k_tde_fuzzy', 'TDE-Fuzzy', 'C0', 1.0),
              ('k_tde_tsm', 'TDE-TSM', 'C1', 1.0),
              ('k_tde_ivf_slope', f'TDE-IVF, {FIS_SLOPE:g} K (the FIS\'s slope at 0)', 'C2',
               FIS_SLOPE))
    for name, label, color, factor in curves:
        rows = _done(results[name])
        tv = [r['effort_tv'] for r in rows]
        err = [r['max_error_deg'] for r in rows]
        ax.plot(tv, err, 'o-', color=color, label=label, ms=4)
        sat = [r for r in rows if r['saturated_steps']]
        ax.plot([r['effort_tv'] for r in sat], [r['max_error_deg'] for r in sat], 'x',
                color='k', ms=7, zorder=4)
        for r in rows:
            scale = r['k_scale'] / factor
            if abs(scale - 1.0) < 1e-9:
                ax.plot(r['effort_tv'], r['max_error_deg'], '*', ms=16, color=color,
                        mec='k', zorder=5)
            if min(abs(scale - x) for x in (0.25, 1.0, 4.0, 8.0)) < 1e-9:
                ax.annotate(f'{scale:g}', (r['effort_tv'], r['max_error_deg']),
                            textcoords='offset points', xytext=(5, 4), fontsize=8,
                            color=color)
        unstable = len(results[name]) - len(rows)
        if unstable:
            ax.plot([], [], ' ', label=f'  ({unstable} unstable K not drawn)')
    ax.plot([], [], 'x', color='k', ms=7, label='torque saturated in some steps')
    if robot == 'at2':
        ax.plot([], [], '*', ms=12, color='0.5', mec='k',
                label="the paper's K = diag(10, 15, 20)")
        return _save(fig, ax, 'tune_k_sweep.png',
                     'K sweeps, AT2 default scenario (3 kg, friction on, the paper\'s protocol)'
                     '\nK = scale x diag(10, 15, 20), scale 0.25 to 8 (numbers: the scale)', 8)
    ax.plot([], [], '*', ms=12, color='0.5', mec='k',
            label="the preset's K (the paper's, base to wrist)")
    return _save(fig, ax, f'tune_k_sweep_{robot}.png',
                 f'K sweeps, {robot} preset (3 kg, friction on, the paper\'s protocol on every '
                 'joint)\nK = scale x the preset\'s, scale 0.25 to 8 (numbers: the scale)', 8)


def plot_scale(results: dict) -> str:
    """Draw TDE-Fuzzy per input scale beside TDE-IVF of the same slope; return the path."""
    fig, ax = _figure()
    ivf = {round(r['k_scale'], 9): r for r in _done(results['scale_tde_ivf_slope']) +
           _done(results['k_tde_ivf_slope'])}
    for i, scale in enumerate(INPUT_SCALES):
        color = f'C{i}'
        rows = [r for r in _done(results['scale_tde_fuzzy']) if r['fis.input_scale'] == scale]
        ax.plot([r['effort_tv'] for r in rows], [r['max_error_deg'] for r in rows], 'o-',
                color=color, ms=4, label=f'TDE-Fuzzy, input_scale {scale:g}')
        matched = [ivf.get(round(FIS_SLOPE * k / scale, 9)) for k in SCALE_K]
        matched = [r for r in matched if r is not None]
        if matched:
            ax.plot([r['effort_tv'] for r in matched], [r['max_error_deg'] for r in matched],
                    's--', color=color, ms=4, mfc='none',
                    label=f'TDE-IVF, same slope ({FIS_SLOPE:g} K / {scale:g})')
    return _save(fig, ax, 'tune_fuzzy_scale.png',
                 'The FIS against a linear compensator of its slope at s = 0\n'
                 f'K scale {", ".join(f"{k:g}" for k in SCALE_K)} along each curve', 7)


def k_table(results: dict) -> str:
    """Return the K sweeps, the three laws side by side, as a Markdown table."""
    laws = (('k_tde_fuzzy', 'TDE-Fuzzy'), ('k_tde_tsm', 'TDE-TSM'),
            ('k_tde_ivf_slope', 'TDE-IVF, 17.5 K'))
    head = ' | '.join(f'{law}: max error [deg] / TV [N m] / max \\|s\\| [rad/s]'
                      for _, law in laws)
    lines = [f'| K scale | {head} |', '|---|' + '---|' * len(laws)]

    def cell(r):
        if r['stopped']:
            return 'unstable'
        sat = f', **{int(r["saturated_steps"])} saturated**' if r['saturated_steps'] else ''
        return f'{r["max_error_deg"]:.5f} / {r["effort_tv"]:.0f} / {r["s_max"]:.4f}{sat}'
    for i, scale in enumerate(K_SCALES):
        rows = [results[name][i] for name, _ in laws]
        lines.append(f'| {scale:.3g} | ' + ' | '.join(cell(r) for r in rows) + ' |')
    return '\n'.join(lines)


def scale_table(results: dict) -> str:
    """Return TDE-Fuzzy per input scale beside TDE-IVF of the same slope, Markdown."""
    ivf = {round(r['k_scale'], 9): r for r in results['scale_tde_ivf_slope'] +
           results['k_tde_ivf_slope']}
    lines = ['| input_scale | K scale | TDE-Fuzzy max error [deg] / TV [N m] | max \\|s\\| / '
             'input_scale | TDE-IVF same slope: max error / TV |', '|---|---|---|---|---|']

    def cell(r):
        if r is None:
            return '–'
        if r['stopped']:
            return 'unstable'
        sat = f', {int(r["saturated_steps"])} saturated' if r['saturated_steps'] else ''
        return f'{r["max_error_deg"]:.5f} / {r["effort_tv"]:.0f}{sat}'
    for r in results['scale_tde_fuzzy']:
        s = r['fis.input_scale']
        x = '–' if r['stopped'] else f'{r["s_max"] / s:.3f}'
        lines.append(f'| {s:g} | {r["k_scale"]:g} | {cell(r)} | {x} | '
                     f'{cell(ivf.get(round(FIS_SLOPE * r["k_scale"] / s, 9)))} |')
    return '\n'.join(lines)


def mbar_table(results: dict) -> str:
    """Return the M-bar window, the three laws side by side, as a Markdown table."""
    laws = ('tdc', 'tde_tsm', 'tde_fuzzy')
    lines = ['| M-bar scale | max \\|\\|I - M^-1 Mbar\\|\\| | ' +
             ' | '.join(f'`{law}`: max error [deg] / TV [N m]' for law in laws) + ' |',
             '|---|---|' + '---|' * len(laws)]

    def cell(r):
        if r['stopped']:
            return f'unstable at {r["stopped"].split(" at ")[1].split(":")[0]}'
        sat = f', **{int(r["saturated_steps"])} saturated**' if r['saturated_steps'] else ''
        return f'{r["max_error_deg"]:.5f} / {r["effort_tv"]:.0f}{sat}'
    for i, scale in enumerate(M_SCALES):
        rows = [results[f'mbar_{law}'][i] for law in laws]
        assert all(r['m_bar_scale'] == scale for r in rows)
        done = [r['stability_max'] for r in rows if not r['stopped']]
        measure = f'{max(done):.3f}' if done else f'> {max(r["stability_max"] for r in rows):.2f}'
        lines.append(f'| {scale:g} | {measure} | ' + ' | '.join(cell(r) for r in rows) + ' |')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run every sweep, draw the figures, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--only', default='', help='comma-separated sweep names')
    parser.add_argument('--robot', default='at2', help='robot preset (at2, kuka_iiwa, panda)')
    args = parser.parse_args(argv)
    table = sweeps(args.robot)
    names = [n for n in args.only.split(',') if n] or list(table)
    results = {name: run(name, table[name], args.workers, args.robot) for name in names}
    if all(n in results for n in ('k_tde_fuzzy', 'k_tde_tsm', 'k_tde_ivf_slope')):
        print(f'\nwritten: {plot_k_sweep(results, args.robot)}\n')
        print(k_table(results))
    if all(n in results for n in ('scale_tde_fuzzy', 'scale_tde_ivf_slope',
                                  'k_tde_ivf_slope')):
        print(f'\nwritten: {plot_scale(results)}\n')
        print(scale_table(results))
    if all(f'mbar_{law}' in results for law in ('tdc', 'tde_tsm', 'tde_fuzzy')):
        print()
        print(mbar_table(results))
    walls = [r['wall_s'] for v in results.values() for r in v]
    print(f'\ntrials: {len(walls)}; wall per trial median {np.median(walls):.2f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
