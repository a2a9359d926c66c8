"""
``fis_surface``: tabulate and plot the FIS compensator against the TSM and linear laws.

    fis_surface [--fis FILE.fis | --params controller.yaml] [--gamma 0.4] [--points N]
                [--out-dir DIR]

Writes, in DIR (default: the current directory):

* ``fis_surface.csv``: columns x, fuzzy, tsm, linear on N points over the input universe
  (x is the raw input s; tsm = sig(x)^gamma = |x|^gamma sign(x); linear = x);
* ``fis_surface.png``: the control surface fuzzy(s) (the paper's Fig. 4);
* ``fis_comparison.png``: the three functions over the whole range (Fig. 10);
* ``fis_comparison_zoom.png``: the same near zero, |s| <= 5 % of the range (Fig. 11);
* ``fis_membership.png``: the input and output sets (Figs. 2 and 3).

The FIS is the paper's unless ``--fis`` (a MATLAB .fis file) or ``--params`` (the
controller's parameter YAML, ``tde_fuzzy_controller: ros__parameters: fis: ...``; missing
``fis`` keys take the paper's values; a non-empty ``fis.file`` loads that .fis file instead,
as the controller does) is given. Prints the paths it wrote.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from typing import Optional, Sequence

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from tde_fuzzy_controller.fuzzy import FisConfig, MamdaniFis, membership, read_fis, write_fis
from tde_fuzzy_controller.ros.fis_parameters import FIS_FILE, from_parameters
from tde_fuzzy_controller.ros.parameters import flatten_parameters

__all__ = ['main', 'load_parameters_yaml', 'surface_table']

NODE = 'tde_fuzzy_controller'
_FIS_STYLE = dict(color='black', linestyle='-', linewidth=1.8, label='FIS')
_LINEAR_STYLE = dict(color='tab:blue', linestyle='--', linewidth=1.5, label='$s$')


def _tsm_style(gamma: float) -> dict:
    return dict(color='red', linestyle=':', linewidth=2.0,
                label=rf'$\mathrm{{sig}}(s)^{{{gamma:g}}}$')


def load_parameters_yaml(path: str) -> FisConfig:
    """
    Return the FisConfig of the ``fis.*`` parameters in a ROS parameter YAML file.

    The parameters are looked up under ``tde_fuzzy_controller`` (or ``/tde_fuzzy_controller``
    or ``/**``) then ``ros__parameters``; nested keys become dotted names. Missing ``fis``
    keys take the paper's values. As in the controller, a non-empty ``fis.file`` defines the
    FIS and the other ``fis.*`` values are ignored; a relative path is looked up from the
    current directory, then from the YAML's. Raises ValueError if the node has no parameters
    there, OSError or ValueError for a bad ``.fis`` file.
    """
    import yaml

    with open(path, encoding='utf-8') as f:
        tree = yaml.safe_load(f) or {}
    for node in (NODE, '/' + NODE, '/**'):
        section = tree.get(node) if isinstance(tree, dict) else None
        if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
            params = flatten_parameters(section['ros__parameters'])
            # fis.file is the node's own parameter, not one of the FIS's (from_parameters).
            fis_file = params.pop(FIS_FILE, '')
            if not isinstance(fis_file, str):
                raise ValueError(f'{FIS_FILE}: expected a string, got {fis_file!r}')
            if fis_file:
                beside = os.path.join(os.path.dirname(os.path.abspath(path)), fis_file)
                return read_fis(fis_file if os.path.exists(fis_file) else beside)
            return from_parameters({k: v for k, v in params.items() if k.startswith('fis.')})
    raise ValueError(f'{path}: no {NODE}: ros__parameters: section')


def surface_table(fis: MamdaniFis, points: int, gamma: float) -> np.ndarray:
    """Return the rows (x, fuzzy, tsm, linear) on ``points`` inputs over the universe."""
    lo, hi = (v * fis.config.input_scale for v in fis.config.input_range)
    x = np.linspace(lo, hi, points)
    return np.column_stack([x, fis.evaluate_array(x), np.sign(x) * np.abs(x) ** gamma, x])


def _figure(width: float = 7.0, height: float = 4.6):
    fig = Figure(figsize=(width, height), dpi=120)
    FigureCanvasAgg(fig)
    return fig


def _finish(fig, ax, title: str, xlabel: str, ylabel: str, path: str) -> None:
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, color='0.85', linewidth=0.6)
    ax.axhline(0.0, color='0.6', linewidth=0.6)
    ax.axvline(0.0, color='0.6', linewidth=0.6)
    fig.tight_layout()
    fig.savefig(path)


def _plot_surface(fis: MamdaniFis, path: str) -> None:
    lo, hi = (v * fis.config.input_scale for v in fis.config.input_range)
    x = np.union1d(np.linspace(lo, hi, 4001), fis.breakpoints * fis.config.input_scale)
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(x, fis.evaluate_array(x), **_FIS_STYLE)
    ax.set_xlim(lo, hi)
    _finish(fig, ax, f'Control surface of the FIS ({fis.config.defuzzifier})',
            'input $s$', 'fuzzy$(s)$', path)


def _plot_comparison(fis: MamdaniFis, gamma: float, half_width: float, title: str,
                     path: str) -> None:
    x = np.union1d(np.linspace(-half_width, half_width, 4001), [0.0])
    lo, hi = (v * fis.config.input_scale for v in fis.config.input_range)
    x = x[(x >= lo) & (x <= hi)]
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(x, fis.evaluate_array(x), zorder=3, **_FIS_STYLE)
    ax.plot(x, np.sign(x) * np.abs(x) ** gamma, zorder=2, **_tsm_style(gamma))
    ax.plot(x, x, zorder=1, **_LINEAR_STYLE)
    ax.set_xlim(x[0], x[-1])
    ax.legend(loc='upper left', framealpha=0.95)
    _finish(fig, ax, title, 'input $s$', 'compensator output', path)


def _plot_membership(config: FisConfig, path: str) -> None:
    fig = _figure(7.0, 6.4)
    panels = (('input', config.input_sets, config.input_range),
              ('output', config.output_sets, config.output_range))
    colors = [f'C{k}' for k in range(10)]
    for row, (kind, sets, (lo, hi)) in enumerate(panels, start=1):
        ax = fig.add_subplot(2, 1, row)
        y = np.union1d(np.linspace(lo, hi, 2001),
                       [v for _, p in sets for v in p if lo <= v <= hi])
        for k, (name, points) in enumerate(sets):
            mu = membership(y, points)
            ax.plot(y, mu, color=colors[k % 10], linewidth=1.5, label=name)
            peak = np.clip(np.mean(points[1:-1]), lo, hi)
            ax.annotate(name, (peak, 1.0), xytext=(0, 3), textcoords='offset points',
                        ha='center', va='bottom', fontsize=8, color=colors[k % 10])
        ax.set_xlim(lo, hi)
        ax.set_ylim(0.0, 1.15)
        ax.set_title(f'{kind.capitalize()} membership functions')
        ax.set_xlabel('$s$ / input_scale' if kind == 'input' else 'output')
        ax.set_ylabel('membership')
        ax.grid(True, color='0.85', linewidth=0.6)
    fig.tight_layout()
    fig.savefig(path)


def _write_csv(rows: np.ndarray, path: str) -> None:
    with open(path, 'w', newline='', encoding='utf-8') as f:
        writer = csv.writer(f)
        writer.writerow(['x', 'fuzzy', 'tsm', 'linear'])
        for row in rows.tolist():
            writer.writerow([repr(v) for v in row])


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; return the exit status."""
    parser = argparse.ArgumentParser(
        prog='fis_surface',
        description='Tabulate and plot the TDE-Fuzzy compensator fuzzy(s) (paper Figs. 4, '
                    '10, 11) against sig(s)^gamma and s.')
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--fis', metavar='FILE.fis', help='MATLAB .fis file of the FIS')
    source.add_argument('--params', metavar='controller.yaml',
                        help='controller parameter YAML (fis.* parameters)')
    parser.add_argument('--gamma', type=float, default=0.4,
                        help='exponent of the TSM function sig(s)^gamma (default 0.4)')
    parser.add_argument('--points', type=int, default=2001,
                        help='rows of the CSV over the input universe (default 2001)')
    parser.add_argument('--out-dir', default='.', help='output directory (default .)')
    parser.add_argument('--export-fis', metavar='OUT.fis',
                        help='also write the FIS as a MATLAB .fis file (e.g. from --params)')
    args = parser.parse_args(argv)
    if args.points < 2:
        parser.error('--points must be at least 2')
    if not (np.isfinite(args.gamma) and args.gamma > 0.0):
        parser.error('--gamma must be a number > 0')
    try:
        if args.fis:
            config = read_fis(args.fis)
        elif args.params:
            config = load_parameters_yaml(args.params)
        else:
            config = FisConfig.paper()
        fis = MamdaniFis(config)
        if args.export_fis:
            write_fis(config, args.export_fis)
            print(args.export_fis)
    except (OSError, ValueError) as error:
        print(f'fis_surface: error: {error}', file=sys.stderr)
        return 1

    os.makedirs(args.out_dir, exist_ok=True)
    paths = {name: os.path.join(args.out_dir, name) for name in (
        'fis_surface.csv', 'fis_surface.png', 'fis_comparison.png',
        'fis_comparison_zoom.png', 'fis_membership.png')}
    _write_csv(surface_table(fis, args.points, args.gamma), paths['fis_surface.csv'])
    lo, hi = (v * config.input_scale for v in config.input_range)
    half = max(abs(lo), abs(hi))
    _plot_surface(fis, paths['fis_surface.png'])
    _plot_comparison(fis, args.gamma, half, 'FIS, TSM and linear functions',
                     paths['fis_comparison.png'])
    _plot_comparison(fis, args.gamma, 0.05 * half,
                     f'Near zero: |s| <= {0.05 * half:g}', paths['fis_comparison_zoom.png'])
    _plot_membership(config, paths['fis_membership.png'])
    for path in paths.values():
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
