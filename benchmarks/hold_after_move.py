#!/usr/bin/env python3
"""
Hold after a move, per TDE law, before and after the quiet hold: printed, never asserted.

Each law runs twice over DDS in lockstep (tde_experiments.hold: a 3 s move by trajectory
to (0.5, 0.8, -0.2) rad, then the hold, 3 kg, friction on), with ``rest.quiet`` false (the
paper's law at rest: before) and true (the quiet hold, the default: after). Printed per law
and joint (waist / shoulder / elbow), over the hold from 4 s to 14 s: the largest
|q_d - q_true| in encoder counts, the torque's total variation per second (N m/s) and its
half-range (N m).

Run with tools/ws_env.sh python benchmarks/hold_after_move.py (about 2 min, after a
colcon build).
"""

from tde_experiments.hold import hold_after_move

LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')


def _joints(values, fmt: str) -> str:
    return ' / '.join(format(v, fmt) for v in values)


def main() -> None:
    print('before: rest.quiet false (the paper\'s law at rest); after: rest.quiet true\n')
    print(f'{"law":10s} {"":6s} {"max |q_d - q_true| [counts]":28s} '
          f'{"torque TV/s [N m/s]":24s} half-range [N m]')
    for law in LAWS:
        for quiet in (False, True):
            r = hold_after_move(law, quiet)
            print(f'{law if not quiet else "":10s} {"after" if quiet else "before":6s} '
                  f'{_joints(r.drift, "5.2f"):28s} {_joints(r.tv_per_s, "5.1f"):24s} '
                  f'{_joints(r.half_range, "4.2f")}', flush=True)


if __name__ == '__main__':
    main()
