"""
``demo``: one closed-loop run on a simulated robot, with a summary of the tracking accuracy.

Starts ``puma_sim`` and ``tde_fuzzy_controller`` in lockstep, composed in one process
(``--processes separate``: as two processes; the results are the same to the bit), runs the
paper's 20 s protocol (every joint out and back, 30 then 45 deg) on the robot preset
(``--robot``: the AT2 by default, ``kuka_iiwa``, ``panda``) and prints, per joint, the RMS
and max tracking error in degrees and the torque's total variation, then the wall time, the
real-time factor, the controller's compute time per step and the stability measure
||I - M^-1 Mbar||. ``--params FILE`` takes the controller's parameters from a params YAML
(``--params-file`` format, e.g. the ``best.yaml`` of ``tune``; its ``puma_sim`` section, if
any, sets the simulator's).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from tde_experiments.analysis.metrics import tracking_summary
from tde_experiments.harness import parse_assignments, PROCESSES, run_closed_loop
from tde_experiments.params_file import read_params_file

__all__ = ['main']


def main(argv: list[str] | None = None) -> int:
    """Run the demo; return the process exit code."""
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.splitlines()[0])
    parser.add_argument('--robot', default=None,
                        help="robot preset: at2, kuka_iiwa or panda (default: the --params "
                             "file's puma_sim robot, else at2)")
    parser.add_argument('--law', default=None,
                        help="control law (default: the --params file's, else tdc)")
    parser.add_argument('--params', metavar='FILE',
                        help='controller parameters from this params YAML (--params-file '
                             'format; a puma_sim section sets the simulator); --ctrl and '
                             '--sim override it')
    parser.add_argument('--duration', type=float, default=20.0, help='simulated s (20)')
    parser.add_argument('--sim', action='append', default=[], metavar='NAME:=VALUE',
                        help='simulator parameter override, repeatable')
    parser.add_argument('--ctrl', action='append', default=[], metavar='NAME:=VALUE',
                        help='controller parameter override, repeatable')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID to use (default: a free one, reserved)')
    parser.add_argument('--processes', choices=PROCESSES, default='composed',
                        help='both nodes in one process (composed, the default: faster) or '
                             'separate')
    parser.add_argument('--json', metavar='FILE', help='also write the summary as JSON')
    args = parser.parse_args(argv)
    controller, sim = {}, {}
    if args.params:
        try:
            controller = read_params_file(args.params)
            sim = read_params_file(args.params, 'puma_sim', required=False)
        except (OSError, ValueError) as err:
            parser.error(str(err))
    controller.update(parse_assignments(args.ctrl))
    sim.update(parse_assignments(args.sim))
    law = args.law or controller.pop('law', 'tdc')
    controller.pop('law', None)
    # The robot picks the controller's preset YAML too, so it is one name for both nodes.
    robot = sim.pop('robot', None)
    if args.robot is not None and robot is not None and robot != args.robot:
        parser.error(f'--robot {args.robot}, but the simulator robot is {robot} (--params or '
                     '--sim): give one')
    args.robot = args.robot or robot or 'at2'

    print(f'demo: {law} on the simulated {args.robot}, {args.duration:g} s in lockstep, '
          f'{args.processes} ...', flush=True)
    try:
        result = run_closed_loop(law, args.duration, sim_params=sim,
                                 controller_params=controller, domain_id=args.domain_id,
                                 robot=args.robot, processes=args.processes)
    except ValueError as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 2
    figures = tracking_summary(result.joint_names, result.position_error, result.true_error,
                               result.effort, result.stability_measure)
    ct = result.compute_time * 1e6
    width = max(10, *(len(name) + 2 for name in result.joint_names))
    print(f'\n{"joint":<{width}}{"RMS error [deg]":>17}{"max error [deg]":>17}'
          f'{"max true error [deg]":>22}{"torque TV [N m]":>17}')
    for name, f in figures['joints'].items():
        print(f'{name:<{width}}{f["rms_error_deg"]:>17.5f}{f["max_error_deg"]:>17.5f}'
              f'{f["max_true_error_deg"]:>22.5f}{f["effort_tv"]:>17.1f}')
    print(f'\nsteps: {len(result.t)}  simulated: {result.duration:.3f} s  wall: '
          f'{result.wall_time:.2f} s  real-time factor: {result.real_time_factor:.2f}x  '
          f'(start-up {result.startup_time:.2f} s not counted)')
    print(f'controller compute time per step: median {np.median(ct):.1f} us, '
          f'p99 {np.percentile(ct, 99):.1f} us, max {ct.max():.1f} us')
    print(f'||I - M^-1 Mbar|| over the run: {np.nanmin(result.stability_measure):.3f} .. '
          f'{np.nanmax(result.stability_measure):.3f}')
    if args.json:
        summary = {
            'robot': args.robot, 'law': result.law, 'processes': args.processes,
            'duration_s': result.duration,
            'steps': len(result.t),
            'stability_measure': {'min': float(np.nanmin(result.stability_measure)),
                                  'max': float(np.nanmax(result.stability_measure))},
            'wall_time_s': result.wall_time, 'real_time_factor': result.real_time_factor,
            'compute_time_us': {'median': float(np.median(ct)),
                                'p99': float(np.percentile(ct, 99)), 'max': float(ct.max())},
            'joints': figures['joints'],
            'stability_measure_max': figures['stability_measure_max'],
            'controller_parameters': controller, 'simulator_parameters': sim,
        }
        with open(args.json, 'w') as f:
            json.dump(summary, f, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
